#!/usr/bin/python3
"""Exceptions stop at the nodelet boundary (test/ros/exception_boundary.test): the throwing probe's callback
throws; the manager keeps every nodelet, the probe's diagnostics turn ERROR naming the exception, and a valid
input afterwards is echoed within 2 s."""
import os
import sys
import threading
import unittest

import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_msgs.msg import String

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import wait_for  # noqa: E402
from fault_util import manager_alive  # noqa: E402

PIPELINE = ['/simulator', '/stripe_triangulation', '/cloud_filter', '/view_acquisition', '/localization', '/mapping',
            '/planner', '/navigation', '/exploration', '/throwing_probe']


class ExceptionBoundaryTest(unittest.TestCase):
    def setUp(self):
        rospy.init_node('exception_boundary_check', anonymous=True)
        self.lock = threading.Lock()
        self.echoes, self.statuses = [], []
        rospy.Subscriber('/throwing_probe/out', String, self._on_echo, queue_size=20)
        rospy.Subscriber('/diagnostics', DiagnosticArray, self._on_diagnostics, queue_size=50)
        self.pub = rospy.Publisher('/throwing_probe/in', String, queue_size=10)
        self.assertTrue(wait_for(lambda: self.pub.get_num_connections() > 0, 60.0), 'the probe did not subscribe')
        loaded = wait_for(lambda: set(PIPELINE) <= set(manager_alive() or []), 60.0)
        self.assertTrue(loaded, 'the pipeline did not load: %s' % manager_alive())

    def _on_echo(self, msg):
        with self.lock:
            self.echoes.append(msg.data)

    def _on_diagnostics(self, msg):
        with self.lock:
            self.statuses += [s for s in msg.status if 'throwing_probe' in s.name]

    def echoed(self, text, timeout_s):
        self.pub.publish(String(data=text))
        return wait_for(lambda: text in self.echoes, timeout_s)

    def error_naming(self, words, timeout_s):
        def find():
            with self.lock:
                return next((s for s in self.statuses if s.level >= DiagnosticStatus.ERROR and words in s.message),
                            None)
        return wait_for(find, timeout_s)

    def test_exceptions_stop_at_the_nodelet_boundary(self):
        self.assertTrue(self.echoed('before', 5.0), 'the probe does not echo')
        for fault, words in (('throw bad input 1', 'bad input 1'), ('throw_unknown', 'unknown type')):
            for _ in range(3):
                self.pub.publish(String(data=fault))
            status = self.error_naming(words, 5.0)
            self.assertIsNotNone(status, '%s: no diagnostic at ERROR naming "%s"' % (fault, words))
            rospy.loginfo('%s: diagnostic "%s"', fault, status.message)
            self.assertNotIn(fault, self.echoes, '%s: the faulty input was echoed' % fault)
            nodelets = manager_alive()
            self.assertIsNotNone(nodelets, '%s: the manager died' % fault)
            self.assertLessEqual(set(PIPELINE), set(nodelets), '%s: nodelets lost: %s' %
                                 (fault, sorted(set(PIPELINE) - set(nodelets))))
            self.assertTrue(self.echoed('after ' + fault, 2.0), '%s: a valid input afterwards was not processed' % fault)
        # Every fault was taken before the last echo; the next diagnostics (every 0.5 s) count all six.
        def counted():
            with self.lock:
                return [kv.value for s in self.statuses for kv in s.values if kv.key == 'callback exceptions'][-1:]
        self.assertTrue(wait_for(lambda: counted() == ['6'], 3.0), 'exceptions counted: %s' % counted())


if __name__ == '__main__':
    import rostest
    rostest.rosrun('trinocular_nbv', 'exception_boundary', ExceptionBoundaryTest)
