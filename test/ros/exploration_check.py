#!/usr/bin/python3
"""The explore action end to end on the simulated office: a budget of 3 views ends with VIEW_BUDGET after
3 views and a driven path, with one progress line per planned view and the state on its topic; pausing
holds the robot, resuming goes on, cancelling ends the exploration as CANCELLED."""
import os
import sys
import unittest

import actionlib
import rospy
import rostest
from std_msgs.msg import String
from std_srvs.srv import Trigger

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import wait_for  # noqa: E402
from route_util import Robot  # noqa: E402
from trinocular_nbv.msg import ExploreAction, ExploreGoal, ExploreResult  # noqa: E402


class ExplorationCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('exploration_check')
        cls.robot = Robot()
        cls.progress, cls.states = [], []
        rospy.Subscriber('/exploration/progress', String, lambda m: cls.progress.append(m.data))
        rospy.Subscriber('/exploration/state', String, lambda m: cls.states.append(m.data))
        cls.client = actionlib.SimpleActionClient('explore', ExploreAction)
        assert cls.client.wait_for_server(rospy.Duration(60.0)), 'no explore action'
        assert cls.robot.wait_ready(), 'the system did not come up'

    def test_1_a_view_budget_ends_the_exploration(self):
        self.client.send_goal(ExploreGoal(max_views=3))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(300.0)), 'no result')
        result = self.client.get_result()
        print('result: %s, %d views, %.2f m; progress: %s' % (result.message, result.views, result.path_length_m,
                                                             self.progress))
        self.assertEqual(result.reason, ExploreResult.VIEW_BUDGET, result.message)
        self.assertEqual(result.views, 3)
        self.assertGreater(result.path_length_m, 0.2, 'the robot drove between the views')
        self.assertEqual(len(self.progress), 2, 'one progress line per planned view')
        self.assertTrue(all(line.startswith('view ') for line in self.progress))
        self.assertTrue({'scanning', 'planning', 'navigating'} <= set(self.states), self.states)
        # The state topic and the action result are separate connections: idle may arrive just after.
        self.assertTrue(wait_for(lambda: self.states[-1] == 'idle', 5.0), self.states)

    def test_2_pause_resume_and_cancel(self):
        pause = rospy.ServiceProxy('/exploration/pause', Trigger)
        resume = rospy.ServiceProxy('/exploration/resume', Trigger)
        self.states[:] = []
        self.client.send_goal(ExploreGoal(max_views=20))
        self.assertTrue(wait_for(lambda: 'navigating' in self.states, 120.0), self.states)
        self.assertTrue(pause().success)
        self.assertTrue(wait_for(lambda: self.states and self.states[-1] == 'paused', 60.0), self.states)
        held = self.robot.true_pose
        rospy.sleep(3.0)
        moved = abs(self.robot.true_pose[0] - held[0]) + abs(self.robot.true_pose[1] - held[1])
        self.assertLess(moved, 0.05, 'the robot holds while paused')
        self.assertTrue(resume().success)
        self.assertTrue(wait_for(lambda: self.states[-1] != 'paused', 30.0), self.states)
        self.client.cancel_goal()
        self.assertTrue(self.client.wait_for_result(rospy.Duration(120.0)))
        self.assertEqual(self.client.get_result().reason, ExploreResult.CANCELLED)
        self.assertEqual(self.client.get_state(), actionlib.GoalStatus.PREEMPTED)


if __name__ == '__main__':
    rostest.rosrun('trinocular_nbv', 'exploration_check', ExplorationCheck)
