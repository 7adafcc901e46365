#!/usr/bin/python3
"""Feeds faulty stereo pairs into the stripe triangulation and checks each is dropped with a diagnostic."""
import copy
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from sensor_msgs.msg import CameraInfo, Image, PointCloud2

from cloud_util import wait_for
from fault_util import OutputWatch, assert_fault_dropped


def image_array(msg):
    return np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.height, msg.step)[:, :msg.width]


def with_pixels(msg, pixels, encoding):
    out = copy.deepcopy(msg)
    out.encoding = encoding
    out.height, out.width = pixels.shape[:2]
    out.step = pixels.strides[0]
    out.data = pixels.tobytes()
    return out


class BadInputTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.pubs = {
            'left': rospy.Publisher('/trinocular/left/image_raw', Image, queue_size=2),
            'left_info': rospy.Publisher('/trinocular/left/camera_info', CameraInfo, queue_size=2),
            'right': rospy.Publisher('/trinocular/right/image_raw', Image, queue_size=2),
            'right_info': rospy.Publisher('/trinocular/right/camera_info', CameraInfo, queue_size=2),
        }
        cls.watch = OutputWatch('/trinocular/points', PointCloud2, 'stripe triangulation')
        cls.valid = cls.capture_valid_pair()
        assert wait_for(lambda: all(p.get_num_connections() > 0 for p in cls.pubs.values()), 30.0), \
            'the triangulation did not subscribe'

    @classmethod
    def capture_valid_pair(cls):
        lock = threading.Lock()
        got = {}

        def keep(key):
            def callback(msg):
                with lock:
                    got.setdefault(key, {})[msg.header.stamp.to_nsec()] = msg
            return callback
        subs = [rospy.Subscriber('/valid/left/image_raw', Image, keep('left')),
                rospy.Subscriber('/valid/left/camera_info', CameraInfo, keep('left_info')),
                rospy.Subscriber('/valid/right/image_raw', Image, keep('right')),
                rospy.Subscriber('/valid/right/camera_info', CameraInfo, keep('right_info'))]

        def complete():
            with lock:
                if len(got) < 4:
                    return None
                stamps = set.intersection(*(set(v) for v in got.values()))
                return {k: got[k][min(stamps)] for k in got} if stamps else None
        pair = wait_for(complete, 60.0)
        for sub in subs:
            sub.unregister()
        assert pair, 'no valid pair from the simulator'
        return pair

    def send(self, pair):
        """Publishes a pair under a fresh stamp (kept on the right image's offset); returns the left stamp."""
        stamp = rospy.Time.now()
        for key, msg in pair.items():
            offset = msg.header.stamp - self.valid[key].header.stamp if key in self.valid else rospy.Duration(0)
            msg.header.stamp = stamp + offset
        for key in ('left_info', 'right_info', 'right', 'left'):
            self.pubs[key].publish(pair[key])
        return stamp

    def fresh(self):
        return {k: copy.deepcopy(v) for k, v in self.valid.items()}

    def send_valid(self):
        return self.send(self.fresh())

    def check_fault(self, name, mutate, expected_words):
        pair = self.fresh()
        mutate(pair)
        assert_fault_dropped(self, self.watch, name, lambda: self.send(pair), self.send_valid, expected_words)

    def check_accepted(self, name, mutate):
        pair = self.fresh()
        mutate(pair)
        stamp = self.send(pair)
        self.assertTrue(self.watch.output_at(stamp, 2.0), '%s: no cloud' % name)

    def test_00_valid_pair_gives_a_cloud(self):
        self.assertTrue(self.watch.output_at(self.send_valid(), 2.0))

    def test_converted_encodings(self):
        def mono16(p):
            for side in ('left', 'right'):
                p[side] = with_pixels(p[side], image_array(p[side]).astype('<u2') * 257, 'mono16')

        def colour(encoding):
            def mutate(p):
                for side in ('left', 'right'):
                    grey = image_array(p[side])
                    p[side] = with_pixels(p[side], np.ascontiguousarray(np.dstack([grey] * 3)), encoding)
            return mutate
        self.check_accepted('mono16', mono16)
        self.check_accepted('bgr8', colour('bgr8'))
        self.check_accepted('rgb8', colour('rgb8'))

    def test_unsupported_encoding(self):
        def mutate(p):
            p['left'].encoding = '32FC1'
        self.check_fault('32FC1 encoding', mutate, 'unsupported encoding')

    def test_size_mismatch(self):
        def mutate(p):
            p['right'] = with_pixels(p['right'], np.ascontiguousarray(image_array(p['right'])[:, :320]), 'mono8')
            p['right_info'].width = 320
        self.check_fault('left/right size mismatch', mutate, 'size mismatch')

    def test_malformed_images(self):
        def short_step(p):
            p['left'].step = p['left'].width - 1

        def short_data(p):
            p['right'].data = p['right'].data[:-100]
        self.check_fault('step shorter than a row', short_step, 'bad image')
        self.check_fault('data shorter than step * height', short_data, 'bad image')

    def test_missing_calibration(self):
        def zero_k(p):
            p['left_info'].K = [0.0] * 9

        def all_zero(p):
            for side in ('left_info', 'right_info'):
                p[side].K = [0.0] * 9
                p[side].P = [0.0] * 12
                p[side].D = []

        def zero_baseline(p):
            p['right_info'].P = list(p['right_info'].P)
            p['right_info'].P[3] = 0.0
        self.check_fault('uncalibrated left camera', zero_k, 'calibration')
        self.check_fault('all-zero camera_info', all_zero, 'calibration')
        self.check_fault('zero baseline', zero_baseline, 'calibration')

    def test_frame_mismatch(self):
        def mutate(p):
            p['left'].header.frame_id = 'some_other_frame'
        self.check_fault('left image frame differs from its camera_info', mutate, 'frame mismatch')

    def test_unsynchronized_pair(self):
        def mutate(p):
            p['right'].header.stamp += rospy.Duration(0.1)
            p['right_info'].header.stamp += rospy.Duration(0.1)
        # Exact sync never pairs these; the diagnostics must say so once enough such pairs arrived.
        pair = None
        for _ in range(8):
            pair = self.fresh()
            mutate(pair)
            stamp = self.send(pair)
            time.sleep(0.1)
        self.assertFalse(self.watch.output_at(stamp, 1.0))
        self.assertIsNotNone(self.watch.diagnostic_naming('unsynchronized', 5.0))
        self.assertTrue(self.watch.output_at(self.send_valid(), 2.0))

    def test_images_without_stripes(self):
        def mutate(p):
            rng = np.random.default_rng(1)
            for side in ('left', 'right'):
                flat = np.clip(rng.normal(40.0, 2.0, (p[side].height, p[side].width)), 0, 255).astype(np.uint8)
                p[side] = with_pixels(p[side], flat, 'mono8')
        self.check_fault('images without stripes', mutate, 'no stripes')

    def test_saturated_images(self):
        def mutate(p):
            for side in ('left', 'right'):
                p[side] = with_pixels(p[side], np.full((p[side].height, p[side].width), 255, np.uint8), 'mono8')
        self.check_fault('saturated images', mutate, 'saturated')


if __name__ == '__main__':
    rospy.init_node('bad_input_triangulation_check')
    rostest.rosrun('trinocular_nbv', 'bad_input_triangulation', BadInputTest)
