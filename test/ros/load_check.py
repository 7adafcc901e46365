#!/usr/bin/python3
"""Stereo sets at 30 Hz and 60 Hz into the triangulation with a slow consumer downstream: dropped, counted,
never queued (see load.test)."""
import os
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from nodelet.srv import NodeletList
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64, UInt64

from cloud_util import wait_for
from fault_util import manager_alive

PHASE_S = 10.0
MAX_RSS_GROWTH_MB = 64.0
MAX_P95_LATENCY_S = 0.5
EXPECTED_NODELETS = {'/simulator', '/stripe_triangulation', '/frame_injector', '/slow_consumer'}


def manager_rss_mb():
    """Resident memory of the nodelet manager process (found by its node name on the command line)."""
    for pid in os.listdir('/proc'):
        if not pid.isdigit():
            continue
        try:
            with open('/proc/%s/cmdline' % pid, 'rb') as f:
                args = f.read().split(b'\0')
            if b'manager' in args and b'__name:=trinocular_manager' in args:
                with open('/proc/%s/status' % pid) as f:
                    for line in f:
                        if line.startswith('VmRSS:'):
                            return int(line.split()[1]) / 1024.0
        except OSError:
            continue
    return None


class Counter:
    def __init__(self, topic):
        self.value = 0
        self.sub = rospy.Subscriber(topic, UInt64, self._on, queue_size=10)

    def _on(self, msg):
        self.value = max(self.value, msg.data)


class LoadTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.latencies = []  # (receive time, latency) of every cloud
        self.diagnostics = []
        self.rate_pub = rospy.Publisher('/frame_injector/rate_hz', Float64, queue_size=1, latch=True)
        self.injected = Counter('/frame_injector/injected')
        self.slow = Counter('/slow_consumer/received')
        rospy.Subscriber('/trinocular/points', PointCloud2, self._on_cloud, queue_size=1, buff_size=2 ** 24)
        rospy.Subscriber('/diagnostics', DiagnosticArray, self._on_diagnostics, queue_size=20)

    def _on_cloud(self, msg):
        now = rospy.Time.now()
        with self.lock:
            self.latencies.append((time.monotonic(), (now - msg.header.stamp).to_sec()))

    def _on_diagnostics(self, msg):
        with self.lock:
            for status in msg.status:
                if status.name.endswith('stripe triangulation'):
                    self.diagnostics.append((time.monotonic(), status))

    def counts(self):
        """The triangulation's counters from its last diagnostic."""
        with self.lock:
            if not self.diagnostics:
                return None
            values = {kv.key: kv.value for kv in self.diagnostics[-1][1].values}
        return {key: int(values[key]) for key in ('left images received', 'left images without a complete set',
                                                  'synchronized pairs', 'pairs triangulated or refused',
                                                  'pairs superseded (dropped under load)')}

    def set_rate(self, hz):
        self.rate_pub.publish(Float64(hz))

    def run_phase(self, hz):
        self.set_rate(hz)
        time.sleep(1.0)
        start = time.monotonic()
        injected0, slow0, counts0 = self.injected.value, self.slow.value, self.counts()
        time.sleep(PHASE_S)
        end = time.monotonic()
        with self.lock:
            lat = [l for t, l in self.latencies if start <= t <= end]
            warnings = [s for t, s in self.diagnostics if start <= t <= end + 1.5 and s.level >= 1]
        phase = {
            'hz': hz,
            'injected_hz': (self.injected.value - injected0) / (end - start),
            'clouds_hz': len(lat) / (end - start),
            'slow_hz': (self.slow.value - slow0) / (end - start),
            'p95_latency_s': float(np.percentile(lat, 95)) if lat else float('inf'),
            'max_latency_s': max(lat) if lat else float('inf'),
            'warnings': warnings,
            'counts': {k: v - counts0[k] for k, v in self.counts().items()},
        }
        rospy.loginfo('load %.0f Hz: injected %.1f Hz, clouds %.1f Hz, slow consumer %.1f Hz, latency p95 %.0f ms '
                      'max %.0f ms; triangulation counters %s', hz, phase['injected_hz'], phase['clouds_hz'],
                      phase['slow_hz'], 1e3 * phase['p95_latency_s'], 1e3 * phase['max_latency_s'], phase['counts'])
        return phase

    def test_load(self):
        self.set_rate(30.0)
        self.assertTrue(wait_for(lambda: self.injected.value > 0, 60.0), 'the injector got no set from the simulator')
        self.assertTrue(wait_for(lambda: self.latencies, 30.0), 'no cloud from the injected sets')
        time.sleep(3.0)
        rss0 = manager_rss_mb()
        self.assertIsNotNone(rss0, 'the manager process was not found')
        counts0 = self.counts()
        injected0 = self.injected.value

        phases = [self.run_phase(30.0), self.run_phase(60.0)]
        rss1 = manager_rss_mb()
        self.set_rate(0.0)
        time.sleep(2.5)
        counts1 = self.counts()
        injected = self.injected.value - injected0
        rospy.loginfo('manager RSS %.1f MB -> %.1f MB; triangulation counters %s -> %s', rss0, rss1, counts0, counts1)

        for phase in phases:
            self.assertGreater(phase['injected_hz'], 0.6 * phase['hz'], 'the injector fell behind: %s' % phase)
            self.assertLess(phase['p95_latency_s'], MAX_P95_LATENCY_S, 'latency grew: %s' % phase)
            # The consumer taking 1 s per cloud must not hold the triangulation back.
            self.assertLess(phase['slow_hz'], 1.2, 'the slow consumer was not slow: %s' % phase)
            self.assertGreater(phase['clouds_hz'], 2.0, 'the slow consumer set the pace: %s' % phase)
        self.assertLess(rss1 - rss0, MAX_RSS_GROWTH_MB, 'the manager grew %.1f MB under load' % (rss1 - rss0))

        # Every pair that reached the triangulation was either handled or dropped and counted.
        pairs = counts1['synchronized pairs'] - counts0['synchronized pairs']
        handled = counts1['pairs triangulated or refused'] - counts0['pairs triangulated or refused']
        superseded = counts1['pairs superseded (dropped under load)'] - counts0['pairs superseded (dropped under load)']
        # One pair may be under way at each reading.
        self.assertLessEqual(abs(pairs - handled - superseded), 2, (pairs, handled, superseded))
        fast = phases[1]
        if fast['clouds_hz'] < 0.8 * fast['injected_hz']:
            self.assertGreater(superseded, 0, 'pairs were lost without a count')
            self.assertTrue(any('superseded' in s.message for s in fast['warnings']),
                            'no WARN diagnostic named the dropped pairs')
        left = counts1['left images received'] - counts0['left images received']
        rospy.loginfo('sets injected %d, left images received %d, pairs %d: handled %d, superseded %d',
                      injected, left, pairs, handled, superseded)
        # The intake callbacks return at once, so the subscriber queues do not overflow: the pairs lost are the
        # ones the triangulation drops and counts.
        self.assertGreaterEqual(left, 0.9 * injected, 'sets lost before the triangulation saw them')

        # Afterwards: everything loaded, and a set at the normal rate gives a cloud within 2 s.
        loaded = rospy.ServiceProxy('/trinocular_manager/list', NodeletList)().nodelets
        self.assertTrue(EXPECTED_NODELETS <= set(loaded), 'nodelets lost: %s' % loaded)
        self.assertIsNotNone(manager_alive())
        with self.lock:
            self.latencies = []
        self.set_rate(5.0)
        self.assertTrue(wait_for(lambda: self.latencies, 2.0), 'no cloud within 2 s after the load')


if __name__ == '__main__':
    rospy.init_node('load_check')
    rostest.rosrun('trinocular_nbv', 'load', LoadTest)
