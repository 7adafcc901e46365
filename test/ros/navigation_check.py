#!/usr/bin/python3
"""The navigation nodelet's move_base action on the simulated office, after one view at the start: a goal
in known free space is reached (true pose within tolerance, heading honoured, plan on empty cells, commands
within the limits); goals in a wall and in unseen space are aborted with a reason and the robot stays; a goal
preempted half-way stops the robot; a contact reported on sim/contact aborts the goal; the diagnostics count
the goals. The tests run in name order on one simulator."""
import math
import sys
import threading
import time
import unittest

import actionlib
from actionlib import SimpleGoalState
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Path
from nav_msgs.srv import GetMap
from std_msgs.msg import Bool

from cloud_util import wait_for
from route_util import Robot, pose_error, wrap, yaw_of

WALL_TIMEOUT_S = 60.0
ROBOT_RADIUS_M = 0.18  # config/navigation.yaml


def make_goal(x, y, yaw, frame='map'):
    goal = MoveBaseGoal()
    goal.target_pose.header.frame_id = frame
    goal.target_pose.header.stamp = rospy.Time.now()
    goal.target_pose.pose.position.x = x
    goal.target_pose.pose.position.y = y
    goal.target_pose.pose.orientation.z = math.sin(0.5 * yaw)
    goal.target_pose.pose.orientation.w = math.cos(0.5 * yaw)
    return goal


class NavigationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.commands = []  # every cmd_vel (linear.x, angular.z)
        cls.plans = []
        cls.feedback = []
        cls.robot = Robot()
        cls.cmd_sub = rospy.Subscriber('cmd_vel', Twist, cls.on_cmd, queue_size=100)
        cls.plan_sub = rospy.Subscriber('navigation/plan', Path, cls.on_plan, queue_size=10)
        cls.statuses = []  # the navigation nodelet's diagnostics
        cls.diag_sub = rospy.Subscriber('/diagnostics', DiagnosticArray, cls.on_diagnostics, queue_size=20)
        cls.client = actionlib.SimpleActionClient('move_base', MoveBaseAction)
        assert cls.robot.wait_ready(), 'the system did not come up'
        assert cls.client.wait_for_server(rospy.Duration(30.0)), 'no move_base action server'
        _, report, _ = cls.robot.take_view()
        assert report.accepted, 'the first view was refused: %s' % report.reason
        rospy.wait_for_service('static_map', 10.0)
        cls.map = rospy.ServiceProxy('static_map', GetMap)().map

    @classmethod
    def on_cmd(cls, msg):
        with cls.lock:
            cls.commands.append((msg.linear.x, msg.angular.z))

    @classmethod
    def on_plan(cls, msg):
        with cls.lock:
            cls.plans.append(msg)

    @classmethod
    def on_diagnostics(cls, msg):
        with cls.lock:
            cls.statuses.extend(st for st in msg.status if st.name.endswith('navigation: navigation'))

    @classmethod
    def on_feedback(cls, feedback):
        with cls.lock:
            cls.feedback.append(feedback)

    def cell_value(self, x, y):
        info = self.map.info
        ix = int(math.floor((x - info.origin.position.x) / info.resolution))
        iy = int(math.floor((y - info.origin.position.y) / info.resolution))
        if not (0 <= ix < info.width and 0 <= iy < info.height):
            return -1
        return self.map.data[iy * info.width + ix]

    def send_and_wait(self, goal):
        self.client.send_goal(goal, feedback_cb=self.on_feedback)
        self.assertTrue(wait_for(lambda: self.client.simple_state == SimpleGoalState.DONE, WALL_TIMEOUT_S),
                        'move_base did not finish within %.0f s' % WALL_TIMEOUT_S)
        return self.client.get_state(), self.client.get_goal_status_text()

    def test_1_goal_in_free_space_is_reached(self):
        x, y, yaw = rospy.get_param('~goal')
        start = self.robot.true_pose
        with self.lock:
            del self.commands[:], self.plans[:], self.feedback[:]
        started = time.monotonic()
        state, text = self.send_and_wait(make_goal(x, y, yaw))
        wall_s = time.monotonic() - started
        self.assertEqual(state, GoalStatus.SUCCEEDED, 'goal not reached: %s' % text)
        rospy.sleep(0.2)
        with self.lock:
            commands, plans, feedback = list(self.commands), list(self.plans), len(self.feedback)
        # Measured at rest (the base decelerates within its limits after the last command).
        self.assertTrue(wait_for(lambda: abs(self.robot.odom.twist.twist.linear.x) < 1e-3 and
                                 abs(self.robot.odom.twist.twist.angular.z) < 1e-3, 10.0), 'the robot did not stop')
        rospy.sleep(0.5)
        error_m, error_rad = pose_error(self.robot.true_pose, (x, y, yaw))
        localized_m, localized_rad = pose_error(self.robot.localized_pose(), (x, y, yaw))
        print('reached in %.1f s wall from %s: "%s"; true pose error %.3f m / %.3f rad, localized %.3f m / %.3f rad; '
              '%d commands (max |v| %.3f m/s, max |w| %.3f rad/s), %d plans, %d feedback' %
              (wall_s, ['%.3f' % v for v in start], text, error_m, error_rad, localized_m, localized_rad,
               len(commands), max(abs(c[0]) for c in commands), max(abs(c[1]) for c in commands), len(plans),
               feedback))
        self.assertLess(error_m, rospy.get_param('~position_tolerance_m'))
        self.assertLess(error_rad, rospy.get_param('~yaw_tolerance_rad'))
        # The commands: some motion, within the limits, forward only, zero at the end.
        self.assertGreater(len(commands), 10)
        self.assertTrue(all(-1e-9 <= v <= 0.3 + 1e-9 and abs(w) <= 1.0 + 1e-9 for v, w in commands), commands)
        self.assertEqual(commands[-1], (0.0, 0.0))
        self.assertGreater(feedback, 0, 'no feedback')
        # The plan: from the robot to the goal, in the map frame, on empty cells once off the robot's own
        # footprint (unseen right after the view: the sensor does not see the floor under the base).
        self.assertGreater(len(plans), 0, 'no plan on navigation/plan')
        plan = plans[0]
        self.assertEqual(plan.header.frame_id, 'map')
        self.assertGreaterEqual(len(plan.poses), 2)
        first, last = plan.poses[0].pose.position, plan.poses[-1].pose.position
        self.assertLess(math.hypot(first.x - start[0], first.y - start[1]), 0.15)
        self.assertLess(math.hypot(last.x - x, last.y - y), 1e-6)
        self.assertLess(abs(wrap(yaw_of(plan.poses[-1].pose.orientation) - yaw)), 1e-6)
        checked = 0
        for a, b in zip(plan.poses, plan.poses[1:]):
            pa, pb = a.pose.position, b.pose.position
            n = max(1, int(math.hypot(pb.x - pa.x, pb.y - pa.y) / 0.01))
            for k in range(n + 1):
                px, py = pa.x + (pb.x - pa.x) * k / n, pa.y + (pb.y - pa.y) * k / n
                if math.hypot(px - first.x, py - first.y) <= ROBOT_RADIUS_M + 0.05:
                    continue
                checked += 1
                value = self.cell_value(px, py)
                self.assertTrue(0 <= value < 50, 'plan crosses a non-empty cell (%d) at (%.3f, %.3f)' % (value, px, py))
        self.assertGreater(checked, 50)

    def assert_refused(self, x, y, words):
        before = self.robot.true_pose
        state, text = self.send_and_wait(make_goal(x, y, 0.0))
        print('goal (%.2f, %.2f): state %d, "%s"' % (x, y, state, text))
        self.assertEqual(state, GoalStatus.ABORTED, 'goal (%.2f, %.2f) not aborted: %s' % (x, y, text))
        self.assertTrue(any(w in text for w in words), 'no reason in "%s"' % text)
        rospy.sleep(0.5)
        moved_m, _ = pose_error(self.robot.true_pose, before)
        self.assertLess(moved_m, 0.01, 'the robot moved for a refused goal')

    def test_2_goal_in_a_wall_is_aborted(self):
        x, y = rospy.get_param('~wall_goal')
        self.assert_refused(x, y, ['occupied', 'does not fit'])

    def test_3_goal_in_unseen_space_is_aborted(self):
        x, y = rospy.get_param('~unseen_goal')
        self.assert_refused(x, y, ['unseen', 'outside the map'])

    def test_4_goal_in_an_unknown_frame_is_aborted(self):
        state, text = self.send_and_wait(make_goal(2.0, 4.25, 0.0, frame='no_such_frame'))
        print('goal in no_such_frame: state %d, "%s"' % (state, text))
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn('no_such_frame', text)

    def test_6_diagnostics_count_the_goals(self):
        def counts():
            with self.lock:
                if not self.statuses:
                    return None
                return {kv.key: kv.value for kv in self.statuses[-1].values}
        self.assertTrue(wait_for(lambda: counts() is not None and counts().get('goals preempted') == '1', 10.0),
                        'diagnostics: %s' % counts())
        values = counts()
        print('diagnostics: %s' % values)
        self.assertEqual(values['goals succeeded'], '1')
        self.assertEqual(values['goals aborted'], '3')
        self.assertIn('no_such_frame', values['last abort reason'])

    def test_5_preempted_goal_stops_the_robot(self):
        x, y, yaw = rospy.get_param('~preempt_goal')
        after_m = rospy.get_param('~preempt_after_m')
        start = self.robot.true_pose
        self.client.send_goal(make_goal(x, y, yaw))
        self.assertTrue(wait_for(lambda: pose_error(self.robot.true_pose, start)[0] > after_m, WALL_TIMEOUT_S),
                        'the robot did not set off: %s' % self.client.get_goal_status_text())
        self.client.cancel_goal()
        self.assertTrue(wait_for(lambda: self.client.get_state() == GoalStatus.PREEMPTED, 10.0),
                        'not preempted: state %d' % self.client.get_state())
        self.assertTrue(wait_for(lambda: abs(self.robot.odom.twist.twist.linear.x) < 1e-3 and
                                 abs(self.robot.odom.twist.twist.angular.z) < 1e-3, 10.0), 'the robot did not stop')
        stopped = self.robot.true_pose
        rospy.sleep(2.0)
        drift_m, drift_rad = pose_error(self.robot.true_pose, stopped)
        remaining_m = math.hypot(stopped[0] - x, stopped[1] - y)
        with self.lock:
            last = self.commands[-1]
        print('preempted %.3f m from the goal, %.3f m from the start; then moved %.4f m / %.4f rad; last cmd_vel %s' %
              (remaining_m, pose_error(stopped, start)[0], drift_m, drift_rad, last))
        self.assertGreater(remaining_m, 0.1, 'the goal was reached before the preemption')
        self.assertLess(drift_m, 1e-3)
        self.assertLess(drift_rad, 1e-3)
        self.assertEqual(last, (0.0, 0.0))

    def test_7_contact_aborts_the_goal(self):
        # A bump as the simulator reports one (sim/contact turning true), injected while the robot drives.
        x, y, yaw = rospy.get_param('~goal')
        contact = rospy.Publisher('sim/contact', Bool, queue_size=1, latch=True)
        self.assertTrue(wait_for(lambda: contact.get_num_connections() > 0, 10.0))
        start = self.robot.true_pose
        self.client.send_goal(make_goal(x, y, yaw))
        self.assertTrue(wait_for(lambda: pose_error(self.robot.true_pose, start)[0] > 0.1, WALL_TIMEOUT_S),
                        'the robot did not set off: %s' % self.client.get_goal_status_text())
        contact.publish(Bool(data=True))
        self.assertTrue(wait_for(lambda: self.client.simple_state == SimpleGoalState.DONE, 10.0))
        state, text = self.client.get_state(), self.client.get_goal_status_text()
        contact.publish(Bool(data=False))
        print('contact: state %d, "%s"' % (state, text))
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn('blocked', text)
        self.assertTrue(wait_for(lambda: abs(self.robot.odom.twist.twist.linear.x) < 1e-3 and
                                 abs(self.robot.odom.twist.twist.angular.z) < 1e-3, 10.0), 'the robot did not stop')


if __name__ == '__main__':
    rospy.init_node('navigation_check')
    rostest.rosrun('trinocular_nbv', 'navigation', NavigationTest, sys.argv)
