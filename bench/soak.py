#!/usr/bin/python3
"""Soak (run by hand, not a test): one manager explores again and again for SIM_MINUTES of simulated time.
Each round empties the maps (mapping/reset_map, planner/reset) and explores from where the robot stands,
VIEWS_PER_ROUND views, so every round plans, drives, senses, registers and maps anew. Prints per round and at the end:
the manager's resident memory, the planner's decision time, the latency of clouds and registrations, and
whether every local map got its registration report; exits non-zero when a bound below is broken.

  source build/devel/setup.bash
  bench/soak.py [--world FILE] [--sim-minutes 30] [--views-per-round 8] [--output DIR]"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import threading
import time
import xmlrpc.client

import actionlib
import rosgraph
import rosnode
import rospy
import tf2_ros
from sensor_msgs.msg import PointCloud2
from std_srvs.srv import Trigger

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '..', 'scripts'))
from explore_runner import free_port  # noqa: E402
from trinocular_nbv.msg import ExploreAction, ExploreGoal, LocalMap, RegistrationReport  # noqa: E402
from trinocular_nbv.srv import PlanView  # noqa: E402

# Bounds, after the first round (start-up allocations, first maps): growth of the manager's resident memory
# from the end of round 1 to the end, of the median decision time from round 2 to the last, cloud latency.
MAX_RSS_GROWTH_MB = 50.0
MAX_DECISION_GROWTH = 2.0
MAX_CLOUD_LATENCY_P95_S = 1.0


class Probe:
    """Latencies (ROS time) of filtered clouds from their stamp and of registration reports from their local
    map's arrival here, and the local maps still waiting for their report."""

    def __init__(self):
        self.lock = threading.Lock()
        self.cloud_latency_s, self.report_latency_s = [], []
        self.local_maps, self.reports = {}, set()  # local maps: stamp -> arrival
        rospy.Subscriber('trinocular/points_filtered', PointCloud2, self._cloud, queue_size=5, buff_size=1 << 24)
        rospy.Subscriber('local_map', LocalMap, self._local_map, queue_size=10, buff_size=1 << 24)
        rospy.Subscriber('registration_report', RegistrationReport, self._report, queue_size=10)

    def _cloud(self, msg):
        with self.lock:
            self.cloud_latency_s.append((rospy.Time.now() - msg.header.stamp).to_sec())

    def _local_map(self, msg):
        with self.lock:
            self.local_maps[msg.header.stamp] = rospy.Time.now()

    def _report(self, msg):
        with self.lock:
            self.reports.add(msg.header.stamp)
            if msg.header.stamp in self.local_maps:
                self.report_latency_s.append((rospy.Time.now() - self.local_maps[msg.header.stamp]).to_sec())

    def unreported(self):
        with self.lock:
            return len(set(self.local_maps) - self.reports), len(self.local_maps)


def manager_rss_mb(pid):
    with open('/proc/%d/status' % pid) as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def manager_pid():
    uri = rosnode.get_api_uri(rosgraph.Master('/soak'), '/trinocular_manager', skip_cache=True)
    return xmlrpc.client.ServerProxy(uri).getPid('/soak')[2]


def percentile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))] if values else float('nan')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--world', default=os.path.join(HERE, '..', 'worlds', 'office.yaml'))
    parser.add_argument('--sim-minutes', type=float, default=30.0)
    parser.add_argument('--views-per-round', type=int, default=8)
    parser.add_argument('--output', default=os.path.join(os.path.expanduser('~'), '.ros', 'trinocular_nbv', 'soak'))
    args = parser.parse_args()
    os.makedirs(args.output, exist_ok=True)

    port = free_port()
    os.environ['ROS_MASTER_URI'] = 'http://localhost:%d' % port
    log = open(os.path.join(args.output, 'launch.log'), 'w')
    launch = subprocess.Popen(['roslaunch', '-p', str(port), os.path.join(HERE, 'soak.launch'),
                               'world:=%s' % os.path.abspath(args.world)], stdout=log, stderr=subprocess.STDOUT)
    try:
        rounds = soak(args)
    finally:
        launch.terminate()
        launch.wait(60)
    with open(os.path.join(args.output, 'soak.json'), 'w') as f:
        json.dump(rounds, f, indent=1)
    return judge(rounds)


def soak(args):
    master = rosgraph.Master('/soak')
    while not rosgraph.is_master_online() or not master.hasParam('/use_sim_time'):
        time.sleep(0.5)  # rospy takes use_sim_time at init
    rospy.init_node('soak')
    probe = Probe()
    explore = actionlib.SimpleActionClient('explore', ExploreAction)
    explore.wait_for_server()
    plan = rospy.ServiceProxy('planner/plan', PlanView)
    reset_map = rospy.ServiceProxy('mapping/reset_map', Trigger)
    reset_planner = rospy.ServiceProxy('planner/reset', Trigger)
    pid = manager_pid()
    tf_buffer = tf2_ros.Buffer()
    tf2_ros.TransformListener(tf_buffer)
    while not tf_buffer.can_transform('map', 'base_link', rospy.Time(0)) and not rospy.is_shutdown():
        time.sleep(0.5)  # the localization takes the initial pose
    start_sim, start_wall = rospy.Time.now().to_sec(), time.monotonic()
    rounds = []
    print('round  sim min  wall min  reason            views  path m  RSS MB  decision ms  cloud p95 s  '
          'report p95 s  unreported')
    while rospy.Time.now().to_sec() - start_sim < 60.0 * args.sim_minutes and not rospy.is_shutdown():
        if rounds:
            reset_map()
            reset_planner()
        with probe.lock:
            probe.cloud_latency_s, probe.report_latency_s = [], []
        explore.send_goal(ExploreGoal(max_views=args.views_per_round))
        if not explore.wait_for_result(rospy.Duration(3600.0)):
            print('round %d: no result within an hour of simulated time' % (len(rounds) + 1))
            break
        result = explore.get_result()
        decision = plan().candidates.planning_time_ms  # on the round's final map
        time.sleep(2.0)  # the last report on its way
        unreported, local_maps = probe.unreported()
        with probe.lock:
            row = {
                'round': len(rounds) + 1,
                'sim_min': (rospy.Time.now().to_sec() - start_sim) / 60.0,
                'wall_min': (time.monotonic() - start_wall) / 60.0,
                'reason': result.message or str(result.reason), 'views': result.views,
                'path_m': result.path_length_m, 'rss_mb': manager_rss_mb(pid), 'decision_ms': decision,
                'cloud_latency_p95_s': percentile(probe.cloud_latency_s, 0.95),
                'report_latency_p95_s': percentile(probe.report_latency_s, 0.95),
                'unreported': unreported, 'local_maps': local_maps,
            }
        rounds.append(row)
        print('%5d  %7.1f  %8.1f  %-16s  %5d  %6.1f  %6.1f  %11.1f  %11.2f  %12.2f  %d of %d'
              % (row['round'], row['sim_min'], row['wall_min'], row['reason'][:16], row['views'], row['path_m'],
                 row['rss_mb'], row['decision_ms'], row['cloud_latency_p95_s'], row['report_latency_p95_s'],
                 unreported, local_maps), flush=True)
    return rounds


def judge(rounds):
    if len(rounds) < 3:
        print('FAIL: %d rounds, too few to judge growth' % len(rounds))
        return 1
    failures = []
    rss_growth = rounds[-1]['rss_mb'] - rounds[0]['rss_mb']
    decisions = [r['decision_ms'] for r in rounds[1:]]
    decision_growth = decisions[-1] / max(statistics.median(decisions), 1e-3)
    cloud_p95 = max(r['cloud_latency_p95_s'] for r in rounds)
    unreported = rounds[-1]['unreported']
    print('memory: %.1f MB after round 1, %.1f MB after round %d (growth %.1f MB, bound %.0f)'
          % (rounds[0]['rss_mb'], rounds[-1]['rss_mb'], len(rounds), rss_growth, MAX_RSS_GROWTH_MB))
    print('decision: last %.1f ms, median %.1f ms (ratio %.2f, bound %.1f)'
          % (decisions[-1], statistics.median(decisions), decision_growth, MAX_DECISION_GROWTH))
    print('cloud latency: worst round p95 %.2f s (bound %.1f); registration reports missing: %d of %d local maps'
          % (cloud_p95, MAX_CLOUD_LATENCY_P95_S, unreported, rounds[-1]['local_maps']))
    if rss_growth > MAX_RSS_GROWTH_MB:
        failures.append('memory grew')
    if decision_growth > MAX_DECISION_GROWTH:
        failures.append('decision time grew')
    if cloud_p95 > MAX_CLOUD_LATENCY_P95_S:
        failures.append('cloud latency')
    if unreported:
        failures.append('dropped registrations')
    print('FAIL: ' + ', '.join(failures) if failures else 'PASS')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
