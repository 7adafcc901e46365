#!/usr/bin/python3
"""One run of the main job (explore_sim.launch) on a world (~world: a shipped one's name, or ~world_file: a
path in the package), checked against the world: coverage at least ~min_coverage, false-free cells under
~max_false_free_fraction of the map's free cells, every accepted registration within
~max_localization_error_m of the true pose, the expected end ~reason and, in target mode, whether the
target was reached (~target_reached, default true)."""
import os
import sys
import unittest

import rospkg
import rospy
import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from explore_sim_util import run_explore_sim  # noqa: E402


class ExplorationCoverageCheck(unittest.TestCase):
    def test_exploration_meets_its_figures(self):
        rospy.init_node('exploration_coverage_check', disable_signals=True)
        package = rospkg.RosPack().get_path('trinocular_nbv')
        if rospy.has_param('~world_file'):
            world_file = os.path.join(package, rospy.get_param('~world_file'))
            world = os.path.splitext(os.path.basename(world_file))[0]
        else:
            world = rospy.get_param('~world')
            world_file = os.path.join(package, 'worlds', world + '.yaml')
        mode = rospy.get_param('~mode')
        args = ['world:=' + world_file, 'mode:=' + mode, 'seed:=%d' % rospy.get_param('~seed', 1)]
        report, output_dir = run_explore_sim('exploration_%s_%s' % (world, mode), args,
                                             rospy.get_param('~timeout_s', 1800.0))
        where = ' (see %s)' % output_dir
        self.assertGreaterEqual(report['coverage'], rospy.get_param('~min_coverage'), 'coverage' + where)
        self.assertLess(report['false_free_fraction'], rospy.get_param('~max_false_free_fraction', 0.005),
                        'false free' + where)
        self.assertIsNotNone(report['localization_max_error_m'], 'no registration accepted' + where)
        self.assertLessEqual(report['localization_max_error_m'], rospy.get_param('~max_localization_error_m', 0.05),
                             'localization' + where)
        self.assertEqual(report['reason'], rospy.get_param('~reason'), report['message'] + where)
        if mode == 'target':
            self.assertEqual(report['target_reached'], rospy.get_param('~target_reached', True),
                             report['message'] + where)


if __name__ == '__main__':
    rostest.rosrun('trinocular_nbv', 'exploration_coverage_check', ExplorationCoverageCheck)
