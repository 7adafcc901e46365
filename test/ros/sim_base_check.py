#!/usr/bin/python3
"""The simulator's differential-drive base, on simulated time: driving, odometry against the truth, the
command timeout, contact with a wall, bad commands, kidnapping through ~set_pose, and initialpose.

The tests run in name order on one simulator; each starts by placing the robot with ~set_pose. Commands are
paced by simulated time (every 0.1 s of it), waits have wall-clock deadlines."""
import math
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Pose2D, PoseStamped, PoseWithCovarianceStamped, Twist
from nav_msgs.msg import Odometry
from std_msgs.msg import Bool

from cloud_util import wait_for
from fault_util import manager_alive

COMMAND_PERIOD_S = 0.1  # simulated time between two cmd_vel messages while driving
WALL_TIMEOUT_S = 20.0


def yaw_of(q):
    return 2.0 * math.atan2(q.z, q.w)


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def pose2d(pose):
    """(x, y, yaw) of a geometry_msgs/Pose."""
    return (pose.position.x, pose.position.y, yaw_of(pose.orientation))


def relative(origin, pose):
    """pose in the frame of origin, both (x, y, yaw)."""
    c, s = math.cos(origin[2]), math.sin(origin[2])
    dx, dy = pose[0] - origin[0], pose[1] - origin[1]
    return (c * dx + s * dy, -s * dx + c * dy, wrap(pose[2] - origin[2]))


class SimBaseTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.odom = []          # every odom message, in order
        cls.true_pose = None   # latest sim/true_pose
        cls.contact = []       # sim/contact values, in order
        cls.initial_pose = None
        cls.statuses = []      # diagnostics of the base
        cls.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.subs = [
            rospy.Subscriber('/odom', Odometry, cls.on_odom, queue_size=200),
            rospy.Subscriber('/sim/true_pose', PoseStamped, cls.on_true_pose, queue_size=50),
            rospy.Subscriber('/sim/contact', Bool, cls.on_contact, queue_size=10),
            rospy.Subscriber('/initialpose', PoseWithCovarianceStamped, cls.on_initial_pose, queue_size=1),
            rospy.Subscriber('/diagnostics', DiagnosticArray, cls.on_diagnostics, queue_size=20),
        ]
        cls.cmd_pub = rospy.Publisher('/cmd_vel', Twist, queue_size=1)
        cls.pose_pub = rospy.Publisher('/simulator/set_pose', Pose2D, queue_size=1)
        deadline_ok = wait_for(lambda: cls.cmd_pub.get_num_connections() > 0 and
                               cls.pose_pub.get_num_connections() > 0 and cls.true_pose is not None, 30.0)
        assert deadline_ok, 'the simulator does not subscribe to cmd_vel and ~set_pose or publish sim/true_pose'
        cls.timeout_s = rospy.get_param('/simulator/command_timeout_s')
        cls.accel = rospy.get_param('/simulator/max_linear_accel_m_s2')

    @classmethod
    def on_odom(cls, msg):
        with cls.lock:
            cls.odom.append(msg)

    @classmethod
    def on_true_pose(cls, msg):
        with cls.lock:
            cls.true_pose = msg

    @classmethod
    def on_contact(cls, msg):
        with cls.lock:
            cls.contact.append(msg.data)

    @classmethod
    def on_initial_pose(cls, msg):
        with cls.lock:
            cls.initial_pose = msg

    @classmethod
    def on_diagnostics(cls, msg):
        with cls.lock:
            cls.statuses.extend(s for s in msg.status if s.name.endswith(': base'))

    # Helpers.
    def latest(self):
        """Latest (odom message, true pose message) once both exist."""
        with self.lock:
            return (self.odom[-1] if self.odom else None), self.true_pose

    def sim_now(self):
        return rospy.get_rostime().to_sec()

    def wait_sim(self, duration_s):
        end = self.sim_now() + duration_s
        self.assertTrue(wait_for(lambda: self.sim_now() >= end, WALL_TIMEOUT_S, 0.005), 'simulated time stalled')

    def place(self, pose):
        """Kidnaps the robot to pose (x, y, yaw) and waits until the truth says so and the base rests."""
        self.pose_pub.publish(Pose2D(x=pose[0], y=pose[1], theta=pose[2]))

        def there():
            odom, truth = self.latest()
            if odom is None or truth is None:
                return False
            p = pose2d(truth.pose)
            return (abs(p[0] - pose[0]) < 1e-9 and abs(p[1] - pose[1]) < 1e-9 and abs(wrap(p[2] - pose[2])) < 1e-6
                    and odom.twist.twist.linear.x == 0.0 and odom.twist.twist.angular.z == 0.0)
        self.assertTrue(wait_for(there, WALL_TIMEOUT_S, 0.005), 'set_pose %s did not place the robot' % (pose,))
        self.wait_sim(0.1)

    def drive(self, v, w, duration_s, until=None):
        """Commands (v, w) every COMMAND_PERIOD_S of simulated time for duration_s or until until() holds;
        returns the simulated time of the last command."""
        start = self.sim_now()
        last = -1.0
        deadline = time.monotonic() + WALL_TIMEOUT_S
        while self.sim_now() - start < duration_s and not (until and until()):
            self.assertLess(time.monotonic(), deadline, 'simulated time stalled while driving')
            if self.sim_now() - last >= COMMAND_PERIOD_S:
                last = self.sim_now()
                msg = Twist()
                msg.linear.x = v
                msg.angular.z = w
                self.cmd_pub.publish(msg)
            time.sleep(0.002)
        return last

    def wait_rest(self, after_s):
        """Waits for an odom message stamped after after_s with zero velocity; returns (odom, truth) poses."""
        def resting():
            odom, _ = self.latest()
            return (odom is not None and odom.header.stamp.to_sec() > after_s and
                    odom.twist.twist.linear.x == 0.0 and odom.twist.twist.angular.z == 0.0)
        self.assertTrue(wait_for(resting, WALL_TIMEOUT_S, 0.005), 'the base did not come to rest')
        self.wait_sim(0.1)
        odom, truth = self.latest()
        return pose2d(odom.pose.pose), pose2d(truth.pose)

    def stop(self):
        self.cmd_pub.publish(Twist())
        return self.sim_now()

    # Tests, in name order.
    def test_1_initial_pose_is_world_start(self):
        with open(rospy.get_param('~world')) as f:
            start = yaml.safe_load(f)['start']
        self.assertTrue(wait_for(lambda: self.initial_pose is not None, WALL_TIMEOUT_S), 'no initialpose')
        msg = self.initial_pose
        self.assertEqual(msg.header.frame_id, 'map')
        self.assertGreater(msg.header.stamp.to_sec(), 0.0)
        p = pose2d(msg.pose.pose)
        self.assertAlmostEqual(p[0], start[0], places=9)
        self.assertAlmostEqual(p[1], start[1], places=9)
        self.assertAlmostEqual(p[2], start[2], places=9)
        cov = msg.pose.covariance
        for i in (0, 7, 35):
            self.assertGreater(cov[i], 0.0)
            self.assertLess(cov[i], 0.01)
        # Nothing drove yet: the robot stands at the start, the odometry at the origin.
        odom, truth = self.latest()
        self.assertIsNotNone(odom)
        for a, b in zip(pose2d(truth.pose), start):
            self.assertAlmostEqual(a, b, places=9)
        self.assertEqual(pose2d(odom.pose.pose), (0.0, 0.0, 0.0))
        self.assertEqual(odom.header.frame_id, 'odom')
        self.assertEqual(odom.child_frame_id, 'base_link')
        self.assertTrue(wait_for(lambda: self.contact, WALL_TIMEOUT_S), 'no latched sim/contact')
        self.assertEqual(self.contact[0], False)

    def test_2_straight_drive_and_odometry(self):
        self.place(rospy.get_param('~free_pose'))
        odom0, true0 = self.wait_rest(0.0)
        with self.lock:
            first = len(self.odom)
        self.drive(0.3, 0.0, 3.0)
        odom1, true1 = self.wait_rest(self.stop() + 0.1)
        # A symmetric trapezoid: 3 s of command cover 0.3 m/s * 3 s.
        moved = relative(true0, true1)
        distance = math.hypot(moved[0], moved[1])
        self.assertAlmostEqual(distance, 0.9, delta=0.1)
        self.assertAlmostEqual(moved[1], 0.0, places=6)
        self.assertAlmostEqual(moved[2], 0.0, places=6)
        # The odometry saw about the same motion, with the noise model's error.
        measured = relative(odom0, odom1)
        error = math.hypot(measured[0] - moved[0], measured[1] - moved[1])
        rospy.loginfo('drove %.4f m: odometry error %.4f m (%.2f %%), heading %.2f deg', distance, error,
                      100.0 * error / distance, math.degrees(wrap(measured[2] - moved[2])))
        self.assertLess(error, rospy.get_param('~max_odom_error_fraction') * distance)
        self.assertGreater(error, 0.0, 'the odometry is perfect: the noise model is off')

        with self.lock:
            driving = [m for m in self.odom[first:] if abs(m.twist.twist.linear.x - 0.3) < 1e-9]
            last = self.odom[-1]
        self.assertGreater(len(driving), 10, 'odom never reported 0.3 m/s')
        # odom and the tf odom -> base_link carry the same pose at the same stamp.
        for msg in (driving[len(driving) // 2], last):
            t = self.tf_buffer.lookup_transform('odom', 'base_link', msg.header.stamp, rospy.Duration(5.0))
            self.assertAlmostEqual(t.transform.translation.x, msg.pose.pose.position.x, places=9)
            self.assertAlmostEqual(t.transform.translation.y, msg.pose.pose.position.y, places=9)
            self.assertAlmostEqual(yaw_of(t.transform.rotation), yaw_of(msg.pose.pose.orientation), places=9)
        # The covariance grows with the distance travelled.
        self.assertGreater(last.pose.covariance[0], driving[0].pose.covariance[0])
        self.assertGreater(last.pose.covariance[35], driving[0].pose.covariance[35])

    def test_3_command_timeout_stops(self):
        self.place(rospy.get_param('~free_pose'))
        _, true0 = self.wait_rest(0.0)
        last = self.drive(0.3, 0.0, 1.5)
        # No stop command: only the timeout brakes the base, from 0.3 m/s at max_linear_accel_m_s2.
        braking_s = 0.3 / self.accel
        _, true1 = self.wait_rest(last + self.timeout_s)
        with self.lock:
            rest_stamp = next(m.header.stamp.to_sec() for m in self.odom if m.header.stamp.to_sec() > last and
                              m.twist.twist.linear.x == 0.0)
        self.assertAlmostEqual(rest_stamp - last, self.timeout_s + braking_s, delta=0.1)
        self.wait_sim(1.0)
        _, true2 = self.latest()
        self.assertEqual(pose2d(true2.pose), true1, 'the base moved again without a command')
        self.assertGreater(relative(true0, true1)[0], 0.3)

    def test_4_contact_at_wall(self):
        wall_pose = rospy.get_param('~wall_pose')
        face = rospy.get_param('~wall_face_x_m')
        radius = rospy.get_param('~robot_radius_m')
        self.place(wall_pose)
        with self.lock:
            self.statuses.clear()
            seen = len(self.contact)
        self.drive(0.3, 0.0, 6.0, until=lambda: True in self.contact[seen:])
        self.assertIn(True, self.contact[seen:], 'no sim/contact true when driving into the wall')
        # Pushing on: the base stays in contact, stopped, the footprint outside the wall.
        self.drive(0.3, 0.0, 1.0)
        odom, truth = self.latest()
        x = truth.pose.position.x
        self.assertEqual(odom.twist.twist.linear.x, 0.0)
        self.assertLessEqual(x + radius, face + 1e-9)
        self.assertGreater(x + radius, face - 0.01, 'stopped short of the wall')
        self.assertAlmostEqual(truth.pose.position.y, wall_pose[1], places=6)
        self.assertEqual(self.contact[-1], True)

        def warned():
            with self.lock:
                return any(s.level == DiagnosticStatus.WARN and 'in contact' in s.message for s in self.statuses)
        self.assertTrue(wait_for(warned, WALL_TIMEOUT_S), 'no WARN "in contact" on /diagnostics')

        # Backing away ends the contact.
        self.drive(-0.2, 0.0, 1.0)
        self.stop()
        self.assertTrue(wait_for(lambda: self.contact[-1] is False, WALL_TIMEOUT_S), 'contact did not end')
        self.assertLess(self.latest()[1].pose.position.x, x - 0.1)

    def test_5_nan_command_ignored(self):
        self.place(rospy.get_param('~free_pose'))
        _, true0 = self.wait_rest(0.0)
        with self.lock:
            self.statuses.clear()
        for field in ('linear.x', 'angular.z'):
            msg = Twist()
            setattr(getattr(msg, field.split('.')[0]), field.split('.')[1], float('nan'))
            self.cmd_pub.publish(msg)
            self.wait_sim(0.2)
        msg = Twist()
        msg.linear.x = 0.3
        msg.angular.z = float('inf')
        self.cmd_pub.publish(msg)
        self.wait_sim(1.0)
        odom, truth = self.latest()
        self.assertEqual(pose2d(truth.pose), true0, 'a non-finite command moved the base')
        self.assertEqual(odom.twist.twist.linear.x, 0.0)
        self.assertIsNotNone(manager_alive('/sim_manager'), 'the manager died')

        def reported():
            with self.lock:
                return any(s.level >= DiagnosticStatus.WARN and 'non-finite cmd_vel' in s.message
                           for s in self.statuses)
        self.assertTrue(wait_for(reported, WALL_TIMEOUT_S), 'no diagnostic naming the non-finite cmd_vel')
        # Valid commands still drive.
        self.drive(0.2, 0.0, 1.0)
        _, true1 = self.wait_rest(self.stop() + 0.1)
        self.assertGreater(relative(true0, true1)[0], 0.05)

    def test_6_set_pose_is_a_kidnap(self):
        self.place(rospy.get_param('~free_pose'))
        odom0, _ = self.wait_rest(0.0)
        kidnap = rospy.get_param('~kidnap_pose')
        self.place(kidnap)
        self.wait_sim(0.5)
        odom, truth = self.latest()
        for a, b in zip(pose2d(truth.pose), kidnap):
            self.assertAlmostEqual(a, b, places=9)
        self.assertEqual(pose2d(odom.pose.pose), odom0, 'the odometry saw the kidnap')
        t = self.tf_buffer.lookup_transform('odom', 'base_link', odom.header.stamp, rospy.Duration(5.0))
        self.assertAlmostEqual(t.transform.translation.x, odom0[0], places=9)
        self.assertAlmostEqual(t.transform.translation.y, odom0[1], places=9)


if __name__ == '__main__':
    rospy.init_node('sim_base_check')
    rostest.rosrun('trinocular_nbv', 'sim_base', SimBaseTest)
