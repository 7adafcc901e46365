"""Driving the simulated robot and taking views for the Python rostests of mapping and localization."""
import math
import time

import actionlib
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry

from trinocular_nbv.msg import AcquireViewAction, AcquireViewGoal, LocalMap, RegistrationReport

from cloud_util import wait_for


def wrap(angle):
    return math.atan2(math.sin(angle), math.cos(angle))


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def compose(a, b):
    """Planar pose a * b, poses as (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap(a[2] + b[2]))


def pose_error(a, b):
    """(translation [m], |rotation| [rad]) between two planar poses."""
    return math.hypot(a[0] - b[0], a[1] - b[1]), abs(wrap(a[2] - b[2]))


class Robot:
    """The test's hands on the simulated robot: drive by cmd_vel on the localized pose, take views."""

    def __init__(self):
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.cmd_pub = rospy.Publisher('cmd_vel', Twist, queue_size=1)
        self.true_pose = None
        self.odom = None
        self.reports = {}
        self.local_maps = {}
        rospy.Subscriber('sim/true_pose', PoseStamped, self._true_pose)
        rospy.Subscriber('odom', Odometry, self._odom)
        rospy.Subscriber('registration_report', RegistrationReport, self._report)
        rospy.Subscriber('local_map', LocalMap, self._local_map)
        self.acquire = actionlib.SimpleActionClient('acquire_view', AcquireViewAction)

    def _true_pose(self, msg):
        p = msg.pose
        self.true_pose = (p.position.x, p.position.y, yaw_of(p.orientation))

    def _odom(self, msg):
        self.odom = msg

    def _report(self, msg):
        self.reports[msg.header.stamp] = msg

    def _local_map(self, msg):
        self.local_maps[msg.header.stamp] = msg

    def wait_ready(self, timeout_s=60.0):
        if not self.acquire.wait_for_server(rospy.Duration(timeout_s)):
            return False
        return wait_for(lambda: self.true_pose is not None and self.odom is not None and
                        self.localized_pose() is not None, timeout_s)

    def localized_pose(self):
        """Pose of base_link in the map frame from tf (map -> odom -> base_link), None when not there."""
        try:
            t = self.tf_buffer.lookup_transform('map', 'base_link', rospy.Time(0)).transform
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
            return None
        return (t.translation.x, t.translation.y, yaw_of(t.rotation))

    def stop(self):
        self.cmd_pub.publish(Twist())
        wait_for(lambda: abs(self.odom.twist.twist.linear.x) < 1e-3 and abs(self.odom.twist.twist.angular.z) < 1e-3,
                 10.0)

    def drive_to(self, x, y, timeout_s=120.0):
        """Turns toward (x, y) in the map frame and drives there on the localized pose; True when reached."""
        deadline = time.monotonic() + timeout_s
        rate = rospy.Rate(20)
        reached = False
        while time.monotonic() < deadline and not rospy.is_shutdown():
            pose = self.localized_pose()
            if pose is None:
                rate.sleep()
                continue
            dx, dy = x - pose[0], y - pose[1]
            distance = math.hypot(dx, dy)
            heading_error = wrap(math.atan2(dy, dx) - pose[2])
            if distance < 0.03 or (distance < 0.1 and math.cos(heading_error) < 0.0):
                reached = True
                break
            cmd = Twist()
            if abs(heading_error) > 0.2 and distance > 0.1:
                cmd.angular.z = max(-1.0, min(1.0, 2.0 * heading_error))
            else:
                cmd.linear.x = max(0.0, min(0.3, 0.8 * distance * math.cos(heading_error)))
                cmd.angular.z = max(-0.5, min(0.5, 1.5 * heading_error)) if distance > 0.1 else 0.0
            self.cmd_pub.publish(cmd)
            rate.sleep()
        self.stop()
        return reached

    def take_view(self, timeout_s=180.0):
        """Runs the AcquireView action with the defaults; returns (result, report, local map) or raises."""
        self.acquire.send_goal(AcquireViewGoal())
        if not self.acquire.wait_for_result(rospy.Duration(timeout_s)):
            raise AssertionError('acquire_view did not finish')
        if self.acquire.get_state() != actionlib.GoalStatus.SUCCEEDED:
            raise AssertionError('acquire_view failed: %s' % self.acquire.get_goal_status_text())
        result = self.acquire.get_result()
        if not wait_for(lambda: result.stamp in self.reports and result.stamp in self.local_maps, 60.0):
            raise AssertionError('no registration report for the local map of %.3f' % result.stamp.to_sec())
        return result, self.reports[result.stamp], self.local_maps[result.stamp]
