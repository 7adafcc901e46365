#!/usr/bin/python3
"""Feeds faulty clouds into the cloud filter and checks each is dropped with a diagnostic."""
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import PointCloud2, PointField

from cloud_util import wait_for
from fault_util import OutputWatch, assert_fault_dropped

FRAME = 'test_sensor_frame'


def make_cloud(points, frame=FRAME):
    """A PointCloud2 with float32 x, y, z from an (N, 3) array."""
    msg = PointCloud2()
    msg.header.frame_id = frame
    msg.height, msg.width = 1, len(points)
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate('xyz')]
    msg.point_step, msg.row_step = 12, 12 * len(points)
    msg.is_dense = True
    msg.data = np.asarray(points, dtype='<f4').tobytes()
    return msg


def wall_points():
    """A dense patch of a vertical wall 1.5 m ahead, within the default height band."""
    y, z = np.meshgrid(np.linspace(-0.5, 0.5, 100), np.linspace(0.3, 1.5, 100))
    return np.column_stack([np.full(y.size, 1.5), y.ravel(), z.ravel()])


class BadInputFilterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.broadcaster = tf2_ros.StaticTransformBroadcaster()
        t = TransformStamped()
        t.header.frame_id, t.child_frame_id = 'base_link', FRAME
        t.transform.rotation.w = 1.0
        cls.broadcaster.sendTransform(t)
        cls.pub = rospy.Publisher('/trinocular/points', PointCloud2, queue_size=5)
        cls.watch = OutputWatch('/trinocular/points_filtered', PointCloud2, 'cloud filter')
        assert wait_for(lambda: cls.pub.get_num_connections() > 0, 30.0), 'the filter did not subscribe'

    def send(self, msg):
        msg.header.stamp = rospy.Time.now()
        self.pub.publish(msg)
        return msg.header.stamp

    def send_valid(self):
        return self.send(make_cloud(wall_points()))

    def check_fault(self, name, msg, expected_words):
        assert_fault_dropped(self, self.watch, name, lambda: self.send(msg), self.send_valid, expected_words)

    def test_00_valid_cloud_is_filtered(self):
        self.assertTrue(self.watch.output_at(self.send_valid(), 2.0))

    def test_nan_and_empty_clouds(self):
        self.check_fault('all-NaN cloud', make_cloud(np.full((500, 3), np.nan)), 'empty cloud')
        self.check_fault('empty cloud', make_cloud(np.zeros((0, 3))), 'empty cloud')
        outside = wall_points()
        outside[:, 2] += 10.0
        self.check_fault('no point inside the height band', make_cloud(outside), 'empty cloud')

    def test_partly_nan_cloud_keeps_the_finite_points(self):
        points = wall_points()
        points[::3] = np.nan
        self.assertTrue(self.watch.output_at(self.send(make_cloud(points)), 2.0))

    def test_missing_tf(self):
        self.check_fault('unknown frame', make_cloud(wall_points(), frame='frame_without_tf'), 'missing tf')

    def test_malformed_clouds(self):
        short = make_cloud(wall_points())
        short.data = short.data[:-7]
        self.check_fault('data shorter than row_step * height', short, 'bad cloud')

        no_z = make_cloud(wall_points())
        no_z.fields = no_z.fields[:2]
        self.check_fault('missing field z', no_z, 'bad cloud')

        mistyped = make_cloud(wall_points())
        mistyped.fields[0].datatype = PointField.FLOAT64
        self.check_fault('x is float64', mistyped, 'bad cloud')

        outside = make_cloud(wall_points())
        outside.fields[2].offset = 10
        self.check_fault('field beyond the point step', outside, 'bad cloud')

        huge = make_cloud(wall_points())
        huge.width, huge.height = 2 ** 31, 2 ** 31
        huge.row_step = 12 * 2 ** 31 % 2 ** 32
        self.check_fault('overflowing size', huge, 'bad cloud')


if __name__ == '__main__':
    rospy.init_node('bad_input_filter_check')
    rostest.rosrun('trinocular_nbv', 'bad_input_filter', BadInputFilterTest)
