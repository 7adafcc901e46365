#!/usr/bin/python3
"""Faults around the exploration executive, on simple_room. The executive's move_base is this checker's
proxy in front of the navigation nodelet, so the test decides when navigation exists and what it does:
1. navigation never comes up: the exploration warns while it waits and ends FAILED, naming move_base;
2. navigation comes up late: the exploration waits for it and goes on;
3. navigation aborts a goal: the goal is blacklisted (no later goal near it) and planning goes on."""
import math
import os
import sys
import threading
import unittest

import actionlib
import rospy
import rostest
from move_base_msgs.msg import MoveBaseAction
from rosgraph_msgs.msg import Log

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import wait_for  # noqa: E402
from route_util import Robot  # noqa: E402
from trinocular_nbv.msg import ExploreAction, ExploreGoal, ExploreResult  # noqa: E402

BLACKLIST_RADIUS_M = 0.5  # launch/exploration.launch
SERVER_TIMEOUT_S = 8.0    # exploration_faults.test


class NavigationProxy:
    """move_base_proxy: aborts the first `aborts` goals, forwards the others to the real move_base."""

    def __init__(self, aborts):
        self.aborts = aborts
        self.goals, self.aborted = [], []
        self.real = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        assert self.real.wait_for_server(rospy.Duration(30.0)), 'no navigation (move_base)'
        self.server = actionlib.SimpleActionServer('move_base_proxy', MoveBaseAction, self.execute, False)
        self.server.start()

    def execute(self, goal):
        p = goal.target_pose.pose.position
        self.goals.append((p.x, p.y))
        if len(self.aborted) < self.aborts:
            self.aborted.append((p.x, p.y))
            self.server.set_aborted(text='injected abort')
            return
        self.real.send_goal(goal)
        while not self.real.wait_for_result(rospy.Duration(0.1)):
            if self.server.is_preempt_requested():
                self.real.cancel_goal()
                self.real.wait_for_result(rospy.Duration(5.0))
                self.server.set_preempted()
                return
        if self.real.get_state() == actionlib.GoalStatus.SUCCEEDED:
            self.server.set_succeeded(self.real.get_result())
        else:
            self.server.set_aborted(self.real.get_result(), self.real.get_goal_status_text())


class ExplorationFaultsCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('exploration_faults_check')
        cls.robot = Robot()
        cls.warnings = []
        cls.lock = threading.Lock()
        rospy.Subscriber('/rosout', Log, cls.on_log, queue_size=100)
        cls.client = actionlib.SimpleActionClient('explore', ExploreAction)
        assert cls.client.wait_for_server(rospy.Duration(60.0)), 'no explore action'
        assert cls.robot.wait_ready(), 'the system did not come up'

    @classmethod
    def on_log(cls, msg):
        if msg.level >= Log.WARN:
            with cls.lock:
                cls.warnings.append(msg.msg)

    def warned(self, text):
        with self.lock:
            return any(text in w for w in self.warnings)

    def test_1_missing_navigation_fails_after_a_wait_with_warnings(self):
        start = rospy.Time.now()
        self.client.send_goal(ExploreGoal(max_views=2))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(SERVER_TIMEOUT_S + 60.0)), 'no result')
        result = self.client.get_result()
        print('without navigation: %s after %.1f s' % (result.message, (rospy.Time.now() - start).to_sec()))
        self.assertEqual(result.reason, ExploreResult.FAILED)
        self.assertIn('move_base', result.message)
        self.assertEqual(result.views, 0)
        self.assertTrue(wait_for(lambda: self.warned('waiting for move_base'), 5.0), 'no warning while waiting')

    def test_2_late_navigation_is_awaited_and_an_aborted_goal_is_blacklisted(self):
        self.client.send_goal(ExploreGoal(max_views=3))
        rospy.sleep(3.0)
        self.assertFalse(self.client.wait_for_result(rospy.Duration(0.1)), 'gave up before navigation came up')
        proxy = NavigationProxy(aborts=1)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(400.0)), 'no result')
        result = self.client.get_result()
        print('goals %s, aborted %s: %s, %d views' % (proxy.goals, proxy.aborted, result.message, result.views))
        self.assertEqual(result.reason, ExploreResult.VIEW_BUDGET, result.message)
        self.assertEqual(result.views, 3)
        self.assertEqual(len(proxy.aborted), 1)
        later = proxy.goals[1:]
        self.assertGreaterEqual(len(later), 2, 'planning did not go on after the abort')
        ax, ay = proxy.aborted[0]
        for x, y in later:
            self.assertGreater(math.hypot(x - ax, y - ay), BLACKLIST_RADIUS_M,
                               'goal (%.2f, %.2f) near the aborted (%.2f, %.2f)' % (x, y, ax, ay))


if __name__ == '__main__':
    rostest.rosrun('trinocular_nbv', 'exploration_faults_check', ExplorationFaultsCheck)
