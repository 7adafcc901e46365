#!/usr/bin/python3
"""The navigation server (move_base) killed and restarted mid-goal. Navigation is a standalone nodelet
process of this checker, so it can die as a crashed move_base does (SIGKILL: no goodbye, no cancel):
1. killed while driving to a view: the exploration warns and waits, the robot stops (the base times its last
   cmd_vel out), the manager and its nodelets live on; restarted, it gets the same goal again, which is not
   blacklisted, and the exploration goes on to its view budget;
2. killed and never back: the exploration ends FAILED within server_timeout_s, naming move_base."""
import math
import os
import signal
import subprocess
import sys
import threading
import time
import unittest

import actionlib
import roslib.packages
import rospy
import rostest
from move_base_msgs.msg import MoveBaseActionGoal
from rosgraph_msgs.msg import Log
from std_msgs.msg import String

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import wait_for  # noqa: E402
from fault_util import manager_alive  # noqa: E402
from route_util import Robot  # noqa: E402
from trinocular_nbv.msg import ExploreAction, ExploreGoal, ExploreResult  # noqa: E402

SERVER_TIMEOUT_S = 8.0  # navigation_restart.test


class ExplorationWatch:
    """The exploration's state, warnings and the goals sent to move_base."""

    def __init__(self):
        self.lock = threading.Lock()
        self.states, self.warnings, self.goals = [], [], []
        rospy.Subscriber('exploration/state', String, self._state, queue_size=50)
        rospy.Subscriber('/rosout', Log, self._log, queue_size=200)
        rospy.Subscriber('move_base/goal', MoveBaseActionGoal, self._goal, queue_size=20)

    def _state(self, msg):
        with self.lock:
            self.states.append(msg.data)

    def _log(self, msg):
        if msg.level >= Log.WARN:
            with self.lock:
                self.warnings.append(msg.msg)

    def _goal(self, msg):
        p = msg.goal.target_pose.pose.position
        with self.lock:
            self.goals.append((p.x, p.y))

    def state(self):
        with self.lock:
            return self.states[-1] if self.states else ''

    def warned(self, text):
        with self.lock:
            return any(text in w for w in self.warnings)

    def goal_count(self):
        with self.lock:
            return len(self.goals)


class Navigation:
    """trinocular_nbv/navigation as a process of its own."""

    def __init__(self):
        self.process = None
        self.executable = roslib.packages.find_node('nodelet', 'nodelet')[0]  # as roslaunch finds it

    def start(self):
        self.process = subprocess.Popen([self.executable, 'standalone', 'trinocular_nbv/navigation',
                                         '__name:=navigation'], start_new_session=True)

    def kill(self):
        os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait()


class NavigationRestartCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('navigation_restart_check')
        cls.robot = Robot()
        cls.watch = ExplorationWatch()
        cls.navigation = Navigation()
        cls.navigation.start()
        cls.client = actionlib.SimpleActionClient('explore', ExploreAction)
        assert cls.client.wait_for_server(rospy.Duration(60.0)), 'no explore action'
        assert cls.robot.wait_ready(), 'the system did not come up'
        cls.nodelets = manager_alive()
        assert cls.nodelets, 'no manager'

    @classmethod
    def tearDownClass(cls):
        if cls.navigation.process and cls.navigation.process.poll() is None:
            cls.navigation.kill()

    def kill_while_driving(self):
        """Kills navigation a second into a drive to a view; returns the goal it was driving to."""
        self.assertTrue(wait_for(lambda: self.watch.state() == 'navigating' and self.moving(), 300.0),
                        'the exploration never drove to a view')
        time.sleep(1.0)
        goal = self.watch.goals[-1]
        self.navigation.kill()
        return goal

    def moving(self):
        odom = self.robot.odom
        return abs(odom.twist.twist.linear.x) > 0.02 or abs(odom.twist.twist.angular.z) > 0.05

    def test_1_killed_mid_goal_and_restarted_the_goal_goes_on(self):
        self.client.send_goal(ExploreGoal(max_views=3))
        goal = self.kill_while_driving()
        killed = time.monotonic()
        goals_before = self.watch.goal_count()
        self.assertTrue(wait_for(lambda: self.watch.state() == 'waiting for navigation', 5.0),
                        'the exploration did not notice (state "%s")' % self.watch.state())
        noticed_s = time.monotonic() - killed
        self.assertTrue(wait_for(lambda: self.watch.warned('move_base went away'), 5.0), 'no warning')
        self.assertTrue(wait_for(lambda: not self.moving(), 5.0), 'the robot did not stop without navigation')
        stopped_at = self.robot.true_pose
        time.sleep(2.0)
        drift = math.hypot(self.robot.true_pose[0] - stopped_at[0], self.robot.true_pose[1] - stopped_at[1])
        self.assertLess(drift, 0.01, 'the robot moved %.3f m without navigation' % drift)
        self.assertEqual(self.watch.state(), 'waiting for navigation')
        self.assertFalse(self.client.wait_for_result(rospy.Duration(0.1)), 'gave up before server_timeout_s')
        self.assertEqual(sorted(manager_alive() or []), sorted(self.nodelets), 'a nodelet of the manager is gone')

        self.navigation.start()
        restarted = time.monotonic()
        self.assertTrue(wait_for(lambda: self.watch.goal_count() > goals_before, 30.0), 'the goal was not sent again')
        print('noticed %.2f s after the kill, restarted after %.1f s, the goal again %.2f s after the restart'
              % (noticed_s, restarted - killed, time.monotonic() - restarted))
        resent = self.watch.goals[goals_before]
        self.assertLess(math.hypot(resent[0] - goal[0], resent[1] - goal[1]), 1e-6,
                        'sent %s, not the goal %s it was driving to' % (resent, goal))
        self.assertTrue(self.watch.warned('move_base is back'))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(400.0)), 'no result')
        result = self.client.get_result()
        print('killed on the way to (%.2f, %.2f), sent again; then %s, %d views'
              % (goal[0], goal[1], result.message, result.views))
        self.assertEqual(result.reason, ExploreResult.VIEW_BUDGET, result.message)
        self.assertEqual(result.views, 3)
        self.assertFalse(self.watch.warned('navigation to (%.2f, %.2f) failed' % goal), 'the goal was blacklisted')

    def test_2_killed_and_never_back_fails_within_the_server_timeout(self):
        self.client.send_goal(ExploreGoal(max_views=3))
        self.kill_while_driving()
        killed = time.time()
        self.assertTrue(self.client.wait_for_result(rospy.Duration(SERVER_TIMEOUT_S + 30.0)), 'no result')
        waited_s = time.time() - killed
        result = self.client.get_result()
        print('killed and not back: %s after %.1f s' % (result.message, waited_s))
        self.assertEqual(result.reason, ExploreResult.FAILED)
        self.assertIn('move_base', result.message)
        self.assertGreater(waited_s, SERVER_TIMEOUT_S - 1.0, 'gave up before server_timeout_s')
        self.assertEqual(sorted(manager_alive() or []), sorted(self.nodelets), 'a nodelet of the manager is gone')


if __name__ == '__main__':
    rostest.rosrun('trinocular_nbv', 'navigation_restart_check', NavigationRestartCheck)
