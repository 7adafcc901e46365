#!/usr/bin/python3
"""The paper's Fig. 10 effect on simple_room, target mode: with w1 = 0.8 (map expansion first) the robot
takes more views and maps more before it reaches the target than with w2 = 0.8 (the target first), which
takes the shorter path. Both runs must reach the target."""
import os
import sys
import unittest

import rospkg
import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from explore_sim_util import run_explore_sim  # noqa: E402


class ExplorationWeightsCheck(unittest.TestCase):
    def test_expansion_weight_explores_more_target_weight_drives_less(self):
        rospy.init_node('exploration_weights_check', disable_signals=True)
        world_file = os.path.join(rospkg.RosPack().get_path('trinocular_nbv'), 'worlds', 'simple_room.yaml')
        reports = {}
        for label, (w1, w2) in (('expansion', (0.8, 0.2)), ('target', (0.2, 0.8))):
            reports[label], _ = run_explore_sim(
                'exploration_weights_%s' % label,
                ['world:=' + world_file, 'mode:=target', 'w1:=%.1f' % w1, 'w2:=%.1f' % w2],
                rospy.get_param('~timeout_s', 900.0))
        expansion, target = reports['expansion'], reports['target']
        for label, report in reports.items():
            self.assertTrue(report['target_reached'], '%s weights: %s' % (label, report['message']))
        print('w1 0.8: %d views, coverage %.3f, path %.2f m; w2 0.8: %d views, coverage %.3f, path %.2f m' % (
            expansion['views'], expansion['coverage'], expansion['path_length_m'],
            target['views'], target['coverage'], target['path_length_m']))
        self.assertGreater(expansion['views'], target['views'])
        self.assertGreater(expansion['coverage'], target['coverage'])
        self.assertLess(target['path_length_m'], expansion['path_length_m'])


if __name__ == '__main__':
    rostest.rosrun('trinocular_nbv', 'exploration_weights_check', ExplorationWeightsCheck)
