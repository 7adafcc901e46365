"""Shared checks of the bad-input rostests: outputs by stamp and diagnostics naming a fault."""
import threading
import time

import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from cloud_util import wait_for


class OutputWatch:
    """Records the stamps of an output topic and the diagnostics of one status."""

    def __init__(self, topic, msg_type, status_name):
        self.lock = threading.Lock()
        self.stamps = set()
        self.statuses = []
        self.status_name = status_name
        self.sub = rospy.Subscriber(topic, msg_type, self._on_output, queue_size=20)
        self.diag_sub = rospy.Subscriber('/diagnostics', DiagnosticArray, self._on_diagnostics, queue_size=20)

    def _on_output(self, msg):
        with self.lock:
            self.stamps.add(msg.header.stamp.to_nsec())

    def _on_diagnostics(self, msg):
        with self.lock:
            for status in msg.status:
                if status.name.endswith(self.status_name):
                    self.statuses.append(status)

    def connected(self):
        return self.sub.get_num_connections() > 0

    def output_at(self, stamp, timeout_s):
        """True when an output with this stamp arrives within timeout_s."""
        return bool(wait_for(lambda: self._has(stamp), timeout_s))

    def _has(self, stamp):
        with self.lock:
            return stamp.to_nsec() in self.stamps

    def clear_diagnostics(self):
        with self.lock:
            self.statuses = []

    def diagnostic_naming(self, words, timeout_s):
        """The first status at WARN or worse whose message contains `words`, or None."""
        def find():
            with self.lock:
                for status in self.statuses:
                    if status.level >= DiagnosticStatus.WARN and words in status.message:
                        return status
            return None
        return wait_for(find, timeout_s)


def manager_alive(manager='/trinocular_manager'):
    """The manager still answers its list service."""
    from nodelet.srv import NodeletList
    try:
        rospy.wait_for_service(manager + '/list', timeout=5.0)
        return rospy.ServiceProxy(manager + '/list', NodeletList)().nodelets
    except (rospy.ROSException, rospy.ServiceException):
        return None


def assert_fault_dropped(test, watch, name, send_fault, send_valid, expected_words):
    """The checks every fault ends with: the faulty input gave no output, a diagnostic at WARN or worse
    names the fault, the manager is alive, and a valid input afterwards gives output within 2 s.
    send_fault and send_valid publish one input each and return its stamp."""
    time.sleep(0.2)
    watch.clear_diagnostics()
    stamp = send_fault()
    test.assertFalse(watch.output_at(stamp, 1.0), '%s: output published for the faulty input' % name)
    status = watch.diagnostic_naming(expected_words, 5.0)
    test.assertIsNotNone(status, '%s: no diagnostic at WARN or worse naming "%s"' % (name, expected_words))
    rospy.loginfo('%s: dropped, diagnostic "%s"', name, status.message)
    test.assertIsNotNone(manager_alive(), '%s: the manager died' % name)
    test.assertTrue(watch.output_at(send_valid(), 2.0), '%s: a valid input afterwards gave no output within 2 s'
                    % name)
