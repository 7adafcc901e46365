#!/usr/bin/python3
"""Range accuracy against a flat wall: depth error statistics at several distances."""
import threading
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Pose2D
from sensor_msgs.msg import CameraInfo, PointCloud2

from cloud_util import cloud_to_array, wait_for


class AccuracyTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.clouds = []
        self.sub = rospy.Subscriber('/trinocular/points', PointCloud2, self.on_cloud, queue_size=5)
        self.pose_pub = rospy.Publisher('/simulator/set_pose', Pose2D, queue_size=1, latch=True)
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)

    def on_cloud(self, msg):
        with self.lock:
            self.clouds.append(msg)

    def camera_offset_x(self):
        """x of the left optical centre in base_link; the optical axis must be base_link's x axis."""
        def lookup():
            try:
                return self.tf_buffer.lookup_transform('base_link', 'left_camera_optical_frame', rospy.Time(0))
            except tf2_ros.TransformException:
                return None
        t = wait_for(lookup, 30.0)
        self.assertIsNotNone(t, 'no tf base_link -> left_camera_optical_frame')
        q = t.transform.rotation
        # The optical z axis expressed in base_link must be +x: R[:,2] = (1, 0, 0).
        z_axis_x = 2.0 * (q.x * q.z + q.w * q.y)
        self.assertAlmostEqual(z_axis_x, 1.0, places=6)
        return t.transform.translation.x

    def test_range_error_within_paper(self):
        distances = rospy.get_param('~distances_m')
        paper = rospy.get_param('~paper_sigma_m')
        face_x = rospy.get_param('~wall_face_x_m')
        frames = rospy.get_param('~frames_per_distance')
        max_outliers = rospy.get_param('~max_outlier_fraction')
        offset = self.camera_offset_x()
        info = rospy.wait_for_message('/trinocular/left/camera_info', CameraInfo, timeout=30.0)
        self.assertEqual(any(abs(k) > 0.0 for k in info.D), rospy.get_param('~distorted', False),
                         'camera_info distortion %s is not what the test expects' % list(info.D))
        results = []
        for distance, sigma_paper in zip(distances, paper):
            self.pose_pub.publish(Pose2D(x=face_x - distance - offset, y=0.0, theta=0.0))
            # Clouds taken before the robot moved are discarded: wait for three fresh frames first.
            with self.lock:
                self.clouds = []
            self.assertTrue(wait_for(lambda: len(self.clouds) >= 3, 60.0), "no clouds after set_pose")
            with self.lock:
                self.clouds = []
            self.assertTrue(wait_for(lambda: len(self.clouds) >= frames, 60.0), 'too few clouds')
            with self.lock:
                z = np.concatenate([cloud_to_array(c)['z'].astype(np.float64) for c in self.clouds[:frames]])
            error = z - distance
            bias = float(np.mean(error))
            sigma = float(np.std(error))
            robust_sigma = 1.4826 * float(np.median(np.abs(error - np.median(error))))
            outliers = float(np.mean(np.abs(error - np.median(error)) > 5.0 * robust_sigma))
            results.append((distance, len(z) / frames, bias, sigma, robust_sigma, outliers, sigma_paper))
            rospy.loginfo('wall at %.2f m: %d points/frame, bias %+.2f mm, std %.2f mm (robust %.2f), '
                          '%.3f %% beyond 5 sigma; paper std %.1f mm', distance, len(z) / frames, 1e3 * bias,
                          1e3 * sigma, 1e3 * robust_sigma, 100.0 * outliers, 1e3 * sigma_paper)
        print('\nrange accuracy, flat wall, default noise')
        print('distance [m]  points/frame  bias [mm]  std [mm]  robust std [mm]  >5 sigma [%]  paper std [mm]')
        for d, n, bias, sigma, robust, outliers, sigma_paper in results:
            print('%12.2f  %12d  %+9.2f  %8.2f  %15.2f  %12.3f  %14.1f' % (d, n, 1e3 * bias, 1e3 * sigma,
                                                                          1e3 * robust, 100 * outliers,
                                                                          1e3 * sigma_paper))
        for d, n, bias, sigma, robust, outliers, sigma_paper in results:
            self.assertGreater(n, 1000, 'too few points at %.1f m' % d)
            self.assertLessEqual(sigma, sigma_paper, 'std at %.1f m' % d)
            self.assertLessEqual(abs(bias), sigma_paper, 'bias at %.1f m' % d)
            self.assertLess(outliers, max_outliers, 'outliers at %.1f m' % d)


if __name__ == '__main__':
    rospy.init_node('accuracy_check')
    rostest.rosrun('trinocular_nbv', 'accuracy', AccuracyTest)
