#!/usr/bin/python3
"""Bad input into the localization nodelet, on simulated time driven by this test: a missing tf, a
featureless or kidnapped local map, empty, NaN and malformed local maps, time going backwards (stamps and
the clock), bad initial poses and invalid parameters. Each is refused or handled with a clear message, map ->
odom is never corrupted and the manager stays up."""
import math
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseWithCovarianceStamped, TransformStamped
from nav_msgs.msg import OccupancyGrid
from nodelet.srv import NodeletLoad, NodeletUnload
from rosgraph_msgs.msg import Clock, Log
from trinocular_nbv.msg import LocalMap, RegistrationReport

from cloud_util import wait_for
from fault_util import OutputWatch, manager_alive
from localization_util import (LocalizationWatch, assert_pose_near, compose, make_grid, make_local_map, pose_of,
                               room_segments, wall_points_local)

INITIAL_POSE = (1.0, 1.0, 0.0)  # ~initial_pose of the test launch
ODOM = (2.0, 1.5, 0.3)          # odometry pose of every local map
DEG = math.pi / 180.0


class SimClock(threading.Thread):
    """Publishes /clock at 100 Hz, one simulated second per wall second; jump() moves it."""

    def __init__(self, start_s):
        super().__init__(daemon=True)
        self.lock = threading.Lock()
        self.t = start_s
        self.pub = rospy.Publisher('/clock', Clock, queue_size=10)

    def run(self):
        while not rospy.is_shutdown():
            with self.lock:
                self.t += 0.01
                msg = Clock(clock=rospy.Time.from_sec(self.t))
            try:
                self.pub.publish(msg)
            except rospy.ROSException:  # shutting down
                return
            time.sleep(0.01)

    def jump(self, dt_s):
        with self.lock:
            self.t += dt_s


def near(actual, expected, tolerance_m=1e-6):
    return actual is not None and math.hypot(actual[0] - expected[0], actual[1] - expected[1]) < tolerance_m and \
        abs(math.atan2(math.sin(actual[2] - expected[2]), math.cos(actual[2] - expected[2]))) < tolerance_m


class BadInputLocalizationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.clock = SimClock(1000.0)
        cls.clock.start()
        assert wait_for(lambda: rospy.Time.now() > rospy.Time(0), 10.0), 'simulated time does not run'
        cls.watch = LocalizationWatch()
        cls.diagnostics = OutputWatch('/registration_report', RegistrationReport, 'localization')
        cls.local_map_pub = rospy.Publisher('/local_map', LocalMap, queue_size=10)
        cls.map_pub = rospy.Publisher('/map', OccupancyGrid, queue_size=1, latch=True)
        cls.initial_pose_pub = rospy.Publisher('/initialpose', PoseWithCovarianceStamped, queue_size=5)
        cls.broadcaster = tf2_ros.StaticTransformBroadcaster()
        assert wait_for(lambda: cls.local_map_pub.get_num_connections() > 0 and
                        cls.initial_pose_pub.get_num_connections() > 0, 30.0), 'the localization did not subscribe'

    # Helpers

    def send(self, points, stamp=None, odom=ODOM, edit=None):
        """Publishes a local map of (N, 3) base-frame points; returns its stamp."""
        stamp = stamp or rospy.Time.now()
        msg = make_local_map(points, odom, stamp)
        if edit:
            edit(msg)
        self.local_map_pub.publish(msg)
        return stamp

    def report_for(self, points, **kwargs):
        stamp = self.send(points, **kwargs)
        report = self.watch.report(stamp)
        self.assertIsNotNone(report, 'no registration_report for the local map at %.3f' % stamp.to_sec())
        rospy.loginfo('report at %.3f: accepted %s, reason "%s"', stamp.to_sec(), report.accepted, report.reason)
        return report

    def current(self):
        value = self.watch.map_from_odom()
        self.assertIsNotNone(value, 'no map -> odom broadcast')
        return value

    def room_seen_from(self, dx_m=0.0, dy_m=0.0, dyaw_rad=0.0):
        """Room points seen from the odometry guess moved by (dx, dy, dyaw) in the map frame."""
        guess = compose(self.current(), ODOM)
        return wall_points_local(room_segments(), (guess[0] + dx_m, guess[1] + dy_m, guess[2] + dyaw_rad))

    def assert_unchanged(self, before, what):
        """map -> odom in the next three broadcasts equals `before`."""
        count = self.watch.tf_count()
        self.assertTrue(wait_for(lambda: self.watch.tf_count() >= count + 3, 5.0), 'map -> odom broadcasts stopped')
        assert_pose_near(self, self.watch.map_from_odom(after=0), before, 1e-9, 1e-9, '%s: map -> odom' % what)

    def assert_rejected(self, points, words, what, **kwargs):
        before = self.current()
        report = self.report_for(points, **kwargs)
        self.assertFalse(report.accepted, '%s: accepted' % what)
        self.assertIn(words, report.reason, what)
        self.assertIsNone(self.watch.pose(report.header.stamp, 0.5), '%s: localized_pose published' % what)
        self.assert_unchanged(before, what)
        return report

    def corrected_registration(self):
        """An accepted registration 5 cm / 1 deg off odometry: map -> odom moves away from the initial pose."""
        report = self.report_for(self.room_seen_from(0.05, 0.03, 1.0 * DEG))
        self.assertTrue(report.accepted, report.reason)
        self.assertTrue(wait_for(lambda: not near(self.watch.map_from_odom(), INITIAL_POSE, 0.03), 5.0),
                        'map -> odom did not move')
        return report

    def publish_initial_pose(self, x, y, yaw, frame='map'):
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = frame
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        msg.pose.covariance[0] = msg.pose.covariance[7] = 0.01
        msg.pose.covariance[35] = 0.003
        self.initial_pose_pub.publish(msg)

    # The cases, in order: each builds on the state the previous left.

    def test_00_missing_tf_keeps_the_initial_pose_pending(self):
        warning = self.watch.log_with('initial pose pending: missing tf', timeout_s=8.0)
        self.assertIsNotNone(warning, 'no warning naming the missing transform')
        self.assertIn("'odom' to 'base_link'", warning.msg)
        self.assertEqual(self.watch.tf_count(), 0, 'map -> odom broadcast without an initial pose')
        report = self.report_for(wall_points_local(room_segments(), compose(INITIAL_POSE, ODOM)))
        self.assertFalse(report.accepted)
        self.assertIn('initial pose', report.reason)
        # Once odom -> base_link exists, the pending initial pose is resolved.
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = 'odom', 'base_link'
        t.transform.rotation.w = 1.0
        self.broadcaster.sendTransform(t)
        self.assertTrue(wait_for(lambda: near(self.watch.map_from_odom(), INITIAL_POSE), 5.0),
                        'map -> odom %s is not the initial pose' % (self.watch.map_from_odom(),))

    def test_01_registration_against_the_map(self):
        self.map_pub.publish(make_grid(room_segments()))
        deadline = time.monotonic() + 10.0
        report = self.report_for(self.room_seen_from())
        while report.map_points == 0 and time.monotonic() < deadline:
            time.sleep(0.2)
            report = self.report_for(self.room_seen_from())
        self.assertGreater(report.map_points, 0, 'the map did not arrive')
        self.assertTrue(report.accepted, report.reason)

    def test_02_featureless_local_map_is_rejected(self):
        guess = compose(self.current(), ODOM)
        one_wall = wall_points_local([((2.0, 0.0), (6.0, 0.0))], guess)
        self.diagnostics.clear_diagnostics()
        report = self.assert_rejected(one_wall, 'does not constrain all', 'one straight wall')
        self.assertIsNotNone(self.diagnostics.diagnostic_naming('registration rejected: featureless', 5.0),
                             'no diagnostic at WARN after the rejection')
        self.assertFalse(report.constrains_all_dof)
        self.assertLess(report.information_eigenvalues[0], 0.02)

    def test_03_kidnap_is_rejected(self):
        report = self.assert_rejected(self.room_seen_from(1.0 / math.sqrt(2), 1.0 / math.sqrt(2), 30.0 * DEG), '',
                                      '1 m / 30 deg kidnap')
        self.assertNotEqual(report.reason, '')
        # Reported at the odometry guess, since the registration is not trusted.
        assert_pose_near(self, pose_of(report.pose.pose), pose_of(report.guess), 1e-9, 1e-9, 'rejected pose')

    def test_04_empty_local_maps_are_rejected(self):
        self.assert_rejected(np.zeros((0, 3)), 'empty', 'no points')
        floor_only = self.room_seen_from()
        floor_only[:, 2] = 0.0
        self.assert_rejected(floor_only, 'empty', 'floor points only')

    def test_05_nan_points_are_dropped(self):
        since = self.watch.log_count()
        points = self.room_seen_from()
        points[::4] = np.nan
        report = self.report_for(points)
        self.assertTrue(report.accepted, report.reason)
        self.assertIsNotNone(self.watch.log_with('non-finite points', since=since), 'no warning about the NaN points')

    def test_06_malformed_inputs_are_dropped(self):
        cases = [('offsets beyond the cloud', lambda m: setattr(m, 'view_offsets', [0, m.cloud.width + 10, 5]),
                  'view offset'),
                 ('an origin per view missing', lambda m: setattr(m, 'view_origins', m.view_origins[:1]),
                  'view origins'),
                 ('a frame other than odom', lambda m: setattr(m.header, 'frame_id', 'base_link'),
                  'not the odom frame'),
                 ('a non-unit quaternion', lambda m: setattr(m.pose.orientation, 'w', 3.0), 'quaternion')]
        # The error log is throttled; the diagnostics name every drop.
        since = self.watch.log_count()
        for what, edit, words in cases:
            before = self.current()
            self.diagnostics.clear_diagnostics()
            stamp = self.send(self.room_seen_from(), edit=edit)
            status = self.diagnostics.diagnostic_naming(words, 5.0)
            self.assertIsNotNone(status, '%s: no diagnostic naming "%s"' % (what, words))
            self.assertIn('bad local map', status.message)
            self.assertIsNone(self.watch.report(stamp, 0.5), '%s: a report for a malformed local map' % what)
            self.assert_unchanged(before, what)
        self.assertIsNotNone(self.watch.log_with('bad local map', min_level=Log.ERROR, since=since))
        # A map in the wrong frame is dropped; the previous one stays in use. The reference seen from here is
        # settled first: each accepted local map adds views to its cells (a cell is a reference point once two
        # views saw it), and a wall on a cell border fills the cells either side as the registered pose varies
        # by micrometres.
        points_before = self.report_for(self.room_seen_from()).map_points
        for _ in range(6):
            points_settled = self.report_for(self.room_seen_from()).map_points
            if points_settled == points_before:
                break
            points_before = points_settled
        self.diagnostics.clear_diagnostics()
        self.map_pub.publish(make_grid([((0, 0), (8, 0))], frame='odom'))
        self.assertIsNotNone(self.diagnostics.diagnostic_naming('bad map', 5.0), 'no diagnostic naming the bad map')
        self.assertIsNotNone(self.watch.log_with('bad map', min_level=Log.ERROR, since=since))
        report = self.report_for(self.room_seen_from())
        self.assertTrue(report.accepted, report.reason)
        self.assertEqual(report.map_points, points_before)

    def test_07_older_stamp_resets_the_state(self):
        last = self.corrected_registration().header.stamp
        since = self.watch.log_count()
        # Between two ticks of the test's clock: no earlier local map has this stamp (whose report would be
        # taken for this one's).
        report = self.report_for(np.zeros((0, 3)), stamp=last - rospy.Duration(1.005))
        self.assertIn('empty', report.reason)
        self.assertIsNotNone(self.watch.log_with('time went backwards', since=since), 'no warning of the reset')
        self.assertTrue(wait_for(lambda: near(self.watch.map_from_odom(), INITIAL_POSE), 5.0),
                        'map -> odom %s not reset to the initial pose' % (self.watch.map_from_odom(),))

    def test_08_clock_going_back_resets_the_state(self):
        self.corrected_registration()
        since = self.watch.log_count()
        self.clock.jump(-20.0)
        self.assertIsNotNone(self.watch.log_with('time went backwards from', since=since), 'no warning of the reset')
        self.assertTrue(wait_for(lambda: near(self.watch.map_from_odom(), INITIAL_POSE), 5.0),
                        'map -> odom %s not reset to the initial pose' % (self.watch.map_from_odom(),))
        # The last stamp is forgotten: local maps of the new time are localized.
        since = self.watch.log_count()
        report = self.report_for(self.room_seen_from())
        self.assertTrue(report.accepted, report.reason)
        self.assertIsNone(self.watch.log_with('older than the last', since=since, timeout_s=0.5))

    def test_09_bad_initial_poses_are_ignored(self):
        for what, args, words in [('far outside the map', (50.0, 50.0, 0.0), 'outside the map'),
                                  ('in the odom frame', (2.0, 2.0, 0.0, 'odom'), 'not the map frame'),
                                  ('not finite', (float('nan'), 2.0, 0.0), 'not finite')]:
            since = self.watch.log_count()
            before = self.current()
            self.publish_initial_pose(*args)
            error = self.watch.log_with(words, min_level=Log.ERROR, since=since)
            self.assertIsNotNone(error, '%s: no error naming "%s"' % (what, words))
            self.assertIn('initial pose ignored', error.msg)
            self.assert_unchanged(before, what)

    def test_10_initial_pose_is_taken(self):
        self.publish_initial_pose(2.0, 1.0, 0.1)
        self.assertTrue(wait_for(lambda: near(self.watch.map_from_odom(), (2.0, 1.0, 0.1)), 5.0),
                        'map -> odom %s is not the new initial pose' % (self.watch.map_from_odom(),))

    def test_11_invalid_parameters_are_fatal_and_the_manager_stays_up(self):
        rospy.wait_for_service('/trinocular_manager/load_nodelet', timeout=10.0)
        load = rospy.ServiceProxy('/trinocular_manager/load_nodelet', NodeletLoad)
        unload = rospy.ServiceProxy('/trinocular_manager/unload_nodelet', NodeletUnload)
        for ns, key, value in [('/bad_iterations', 'icp_max_iterations', 0),
                               ('/bad_band', 'min_obstacle_height_m', 2.5)]:
            since = self.watch.log_count()
            rospy.set_param(ns + '/localization/' + key, value)
            self.assertTrue(load(name=ns + '/localization', type='trinocular_nbv/localization', remap_source_args=[],
                                 remap_target_args=[], my_argv=[], bond_id='').success)
            fatal = self.watch.log_with(key, min_level=Log.FATAL, since=since)
            self.assertIsNotNone(fatal, '%s: no FATAL naming %s' % (ns, key))
            topics = [name for name, _ in rospy.get_published_topics()]
            self.assertNotIn(ns + '/registration_report', topics)
            self.assertNotIn(ns + '/localized_pose', topics)
            self.assertIsNotNone(manager_alive(), '%s: the manager died' % ns)
            self.assertTrue(unload(name=ns + '/localization').success)
        nodelets = manager_alive()
        self.assertIsNotNone(nodelets, 'the manager died')
        self.assertIn('/localization', nodelets)
        # And the localization still works.
        report = self.report_for(self.room_seen_from())
        self.assertTrue(report.accepted, report.reason)


if __name__ == '__main__':
    rospy.init_node('bad_input_localization_check')
    rostest.rosrun('trinocular_nbv', 'bad_input_localization', BadInputLocalizationTest)
