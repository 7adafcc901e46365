#!/usr/bin/python3
"""The localization nodelet on synthetic input: a bootstrap on an empty global map, then a local map seen
from a pose offset from odometry is registered, map -> odom corrected and broadcast future-dated."""
import math
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import OccupancyGrid
from trinocular_nbv.msg import LocalMap

from cloud_util import wait_for
from localization_util import (LocalizationWatch, assert_pose_near, compose, invert, make_grid, make_local_map,
                               occupied_cells, pose_of, room_segments, wall_points_local)

INITIAL_POSE = (1.0, 1.0, 0.0)  # ~initial_pose of the test launch; odom -> base_link is the identity
DEG = math.pi / 180.0


class LocalizationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.broadcaster = tf2_ros.StaticTransformBroadcaster()
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = 'odom', 'base_link'
        t.transform.rotation.w = 1.0
        cls.broadcaster.sendTransform(t)
        cls.watch = LocalizationWatch()
        cls.local_map_pub = rospy.Publisher('/local_map', LocalMap, queue_size=10)
        cls.map_pub = rospy.Publisher('/map', OccupancyGrid, queue_size=1, latch=True)
        assert wait_for(lambda: cls.local_map_pub.get_num_connections() > 0, 30.0), 'no subscriber of local_map'
        assert wait_for(lambda: cls.watch.tf_count() > 0, 10.0), 'no map -> odom broadcast'

    def send(self, odom_pose, truth):
        """A local map of the room seen from `truth` (map frame) whose odometry says odom_pose; its report."""
        stamp = rospy.Time.now()
        self.local_map_pub.publish(make_local_map(wall_points_local(room_segments(), truth), odom_pose, stamp))
        report = self.watch.report(stamp)
        self.assertIsNotNone(report, 'no registration_report for the local map at %.3f' % stamp.to_sec())
        return report

    def test_0_initial_pose_and_bootstrap(self):
        assert_pose_near(self, self.watch.map_from_odom(), INITIAL_POSE, 1e-6, 1e-6, 'map -> odom from ~initial_pose')
        # No global map yet: the first local map goes in at its odometry pose.
        report = self.send((0.0, 0.0, 0.0), INITIAL_POSE)
        self.assertTrue(report.accepted, report.reason)
        self.assertTrue(report.bootstrap)
        self.assertEqual(report.reason, '')
        self.assertEqual(report.map_points, 0)
        self.assertGreater(report.local_points, 200)
        self.assertEqual(report.header.frame_id, 'map')
        assert_pose_near(self, pose_of(report.pose.pose), INITIAL_POSE, 1e-6, 1e-6, 'bootstrap pose')
        assert_pose_near(self, pose_of(report.guess), INITIAL_POSE, 1e-6, 1e-6, 'bootstrap guess')
        self.assertIsNotNone(self.watch.pose(report.header.stamp), 'no localized_pose for the bootstrap')
        assert_pose_near(self, self.watch.map_from_odom(), INITIAL_POSE, 1e-6, 1e-6, 'map -> odom after bootstrap')

    def test_1_registration_corrects_odometry(self):
        # A map emptied after the bootstrap (the mapper was reset) clears the reference of registered
        # points, so this registration runs against the occupied cells of the grid published next.
        self.map_pub.publish(make_grid([]))
        rospy.sleep(1.0)
        grid = make_grid(room_segments())
        self.map_pub.publish(grid)
        rospy.sleep(1.0)  # the grid must be there before the local map, or it would bootstrap again
        odom = (2.0, 1.5, 0.3)
        guess = compose(INITIAL_POSE, odom)
        truth = (guess[0] + 0.10, guess[1] - 0.05, guess[2] + 3.0 * DEG)
        # Until the latched map has arrived the local map is a bootstrap, which leaves map -> odom as it is.
        deadline = time.monotonic() + 10.0
        report = self.send(odom, truth)
        while report.map_points == 0 and time.monotonic() < deadline:
            time.sleep(0.2)
            report = self.send(odom, truth)
        rospy.loginfo('report: accepted %s, reason "%s", goodness %.3f, matched %d of %d, map points %d, '
                      'eigenvalues %s, correction %.4f m %.3f deg, rms %.4f m', report.accepted, report.reason,
                      report.goodness, report.matched_points, report.local_points, report.map_points,
                      np.round(report.information_eigenvalues, 4), report.correction_m,
                      math.degrees(report.correction_rad), report.rms_residual_m)
        self.assertEqual(report.map_points, occupied_cells(grid))
        self.assertTrue(report.accepted, report.reason)
        self.assertFalse(report.bootstrap)
        self.assertTrue(report.constrains_all_dof)
        self.assertGreaterEqual(report.goodness, 0.6)
        self.assertGreaterEqual(report.matched_points, 50)
        assert_pose_near(self, pose_of(report.guess), guess, 1e-6, 1e-6, 'guess')
        assert_pose_near(self, pose_of(report.pose.pose), truth, 0.01, 0.2 * DEG, 'registered pose')
        self.assertAlmostEqual(report.correction_m, math.hypot(0.10, 0.05), delta=0.01)
        self.assertAlmostEqual(report.correction_rad, 3.0 * DEG, delta=0.2 * DEG)
        covariance = np.array(report.pose.covariance).reshape(6, 6)
        self.assertTrue(np.isfinite(covariance).all())
        self.assertTrue((np.diag(covariance)[[0, 1, 5]] > 0).all())
        self.assertLess(math.sqrt(covariance[0, 0]), 0.01)

        pose = self.watch.pose(report.header.stamp)
        self.assertIsNotNone(pose, 'no localized_pose for the accepted registration')
        self.assertEqual(pose.header.frame_id, 'map')
        self.assertTrue(np.isfinite(pose.pose.covariance).all())
        assert_pose_near(self, pose_of(pose.pose.pose), pose_of(report.pose.pose), 1e-9, 1e-9, 'localized_pose')

        # map -> odom now carries the odometry to the registered pose.
        expected = compose(pose_of(report.pose.pose), invert(odom))
        assert_pose_near(self, compose(expected, odom), truth, 0.01, 0.2 * DEG, 'corrected map -> odom')
        self.assertTrue(wait_for(lambda: near(self.watch.map_from_odom(), expected), 5.0),
                        'map -> odom %s is not the correction %s' % (self.watch.map_from_odom(), expected))
        assert_pose_near(self, self.watch.map_from_odom(), expected, 0.01, 0.2 * DEG, 'map -> odom')
        # Future-dated: stamped ahead of the time it was received.
        count = self.watch.tf_count()
        self.assertIsNotNone(self.watch.map_from_odom(after=count))
        transform, received = self.watch.latest_tf()
        self.assertGreater(transform.header.stamp, received, 'map -> odom is not future-dated')


def near(actual, expected, tolerance_m=0.01):
    return actual is not None and math.hypot(actual[0] - expected[0], actual[1] - expected[1]) < tolerance_m


if __name__ == '__main__':
    rospy.init_node('localization_check')
    rostest.rosrun('trinocular_nbv', 'localization', LocalizationTest)
