#!/usr/bin/python3
"""Checks the probes' reports: on every hop both probes got the same object for the same stamp."""
import collections
import threading
import time
import unittest

import rospy
import rostest
from std_msgs.msg import String

TOPICS = ['trinocular/left/image_raw', 'trinocular/right/image_raw', 'trinocular/left/camera_info',
          'trinocular/right/camera_info', 'trinocular/points', 'trinocular/points_filtered']
MESSAGES_PER_TOPIC = 3


class ZeroCopyTest(unittest.TestCase):
    def test_every_hop_shares_the_message(self):
        lock = threading.Lock()
        seen = {'a': collections.defaultdict(dict), 'b': collections.defaultdict(dict)}

        def record(probe):
            def callback(msg):
                topic, stamp, address = msg.data.split()
                with lock:
                    seen[probe][topic][stamp] = address
            return callback

        subs = [rospy.Subscriber('/probe_%s/report' % p, String, record(p)) for p in 'ab']

        def common():
            with lock:
                return {t: sorted(set(seen['a'][t]) & set(seen['b'][t])) for t in TOPICS}

        deadline = time.monotonic() + 90.0
        while not rospy.is_shutdown() and time.monotonic() < deadline:
            if all(len(stamps) >= MESSAGES_PER_TOPIC for stamps in common().values()):
                break
            time.sleep(0.2)
        for sub in subs:
            sub.unregister()

        shared = common()
        for topic in TOPICS:
            stamps = shared[topic]
            self.assertGreaterEqual(len(stamps), MESSAGES_PER_TOPIC,
                                    '%s: only %d messages seen by both probes' % (topic, len(stamps)))
            for stamp in stamps:
                a, b = seen['a'][topic][stamp], seen['b'][topic][stamp]
                self.assertEqual(a, b, '%s at %s: probes got different objects (%s, %s): the hop serializes'
                                 % (topic, stamp, a, b))
            rospy.loginfo('%s: %d messages shared by both probes', topic, len(stamps))


if __name__ == '__main__':
    rospy.init_node('zero_copy_check')
    rostest.rosrun('trinocular_nbv', 'zero_copy', ZeroCopyTest)
