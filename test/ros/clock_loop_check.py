#!/usr/bin/python3
"""Clock jumps backwards (see clock_loop.test). Live (this test's graph): the standing robot's sensing chain while
launch/record.launch records. Loop: launch/playback.launch with loop:=true on a ROS master of its own; a probe
(this file with --probe, on that master) records the wall time of every /clock, filtered cloud and map -> odom,
and the nodelets loaded at the end; this test checks the recovery after each jump.

With --probe OUT JUMPS this file is the probe: it writes what it saw to OUT (JSON) once /clock jumped back
JUMPS times and the pipeline had 4 s more."""
import bisect
import json
import os
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import wait_for  # noqa: E402
from playback_util import inbound_topics, run_playback_probe  # noqa: E402

PROBE = '--probe'
NODELETS = {'/stripe_triangulation', '/cloud_filter', '/view_acquisition', '/localization', '/mapping'}
RECOVERY_S = 2.0
# map -> odom is future-dated by the localization's transform_tolerance_s and broadcast at tf_rate_hz: a
# stamp further behind the clock than a few periods is stale.
MAX_STALENESS_S = 0.5


def probe(out_path, jumps):
    import rospy
    from nodelet.srv import NodeletList
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import PointCloud2
    from tf2_msgs.msg import TFMessage

    rospy.init_node('clock_loop_probe', disable_signals=True)
    seen = {'clock': [], 'cloud': [], 'map_odom': []}  # (wall s, stamp s)

    def on_clock(msg):
        seen['clock'].append((time.monotonic(), msg.clock.to_sec()))

    def on_cloud(msg):
        seen['cloud'].append((time.monotonic(), msg.header.stamp.to_sec()))

    def on_tf(msg):
        for t in msg.transforms:
            if t.header.frame_id == 'map' and t.child_frame_id == 'odom':
                seen['map_odom'].append((time.monotonic(), t.header.stamp.to_sec()))

    rospy.Subscriber('/clock', Clock, on_clock, queue_size=50)
    rospy.Subscriber('/trinocular/points_filtered', PointCloud2, on_cloud, queue_size=5)
    rospy.Subscriber('/tf', TFMessage, on_tf, queue_size=50)

    def jumps_seen():
        clock = list(seen['clock'])
        return sum(1 for a, b in zip(clock, clock[1:]) if b[1] < a[1])

    result = {'error': None}
    try:
        if not wait_for(lambda: jumps_seen() >= jumps, 240.0, 0.2):
            raise RuntimeError('/clock jumped back %d times, not %d' % (jumps_seen(), jumps))
        time.sleep(4.0)
        rospy.wait_for_service('/trinocular_manager/list', 10.0)
        result['nodelets'] = rospy.ServiceProxy('/trinocular_manager/list', NodeletList)().nodelets
    except Exception as e:  # reported to the test, which fails on it
        result['error'] = str(e)
    result.update({k: list(v) for k, v in seen.items()})
    with open(out_path, 'w') as f:
        json.dump(result, f)
    rospy.signal_shutdown('done')


def jump_times(clock):
    """Wall times at which /clock went back, with the clock before and after."""
    return [(b[0], a[1], b[1]) for a, b in zip(clock, clock[1:]) if b[1] < a[1]]


class ClockLoopCheck(unittest.TestCase):
    def test_outputs_recover_after_every_jump(self):
        import rosgraph
        import rosnode
        import rospkg
        import rospy

        rospy.init_node('clock_loop_check')
        bag = rospy.get_param('~bag')
        record_s = rospy.get_param('~record_s', 8.0)
        loops = rospy.get_param('~loops', 3)
        artifacts = os.path.join(rospkg.get_test_results_dir(), 'trinocular_nbv')
        os.makedirs(artifacts, exist_ok=True)

        master = rosgraph.Master('/clock_loop_check')
        recorded = {'/trinocular/left/image_raw', '/trinocular/right/image_raw', '/trinocular/left/camera_info',
                    '/trinocular/right/camera_info', '/trinocular/projector_info', '/joint_states', '/odom', '/tf',
                    '/tf_static'}
        self.assertTrue(wait_for(lambda: recorded <= inbound_topics(master, '/record'), 60.0, 0.5),
                        'the recorder is not connected to %s' % sorted(recorded - inbound_topics(master, '/record')))
        start = rospy.Time.now()
        self.assertTrue(wait_for(lambda: (rospy.Time.now() - start).to_sec() >= record_s, 120.0, 0.2),
                        'the simulated clock did not advance')
        rosnode.kill_nodes(['/record'])
        self.assertTrue(wait_for(lambda: os.path.exists(bag) and not os.path.exists(bag + '.active'), 60.0, 0.5),
                        'the bag %s was not closed' % bag)
        rosnode.kill_nodes(['/trinocular_manager'])

        probe_out = os.path.join(artifacts, 'clock_loop_probe.json')
        seen = run_playback_probe(['bag:=' + bag, 'loop:=true', 'start_delay_s:=3.0'],
                                  [os.path.abspath(__file__), PROBE, probe_out, str(loops)], probe_out,
                                  os.path.join(artifacts, 'clock_loop_playback.log'), 280)
        self.assertIsNone(seen['error'], seen['error'])
        self.assertTrue(NODELETS <= set(seen['nodelets']), 'nodelets lost: %s' % seen['nodelets'])

        jumps = jump_times(seen['clock'])[:loops]
        clouds, map_odom, clock = seen['cloud'], seen['map_odom'], seen['clock']
        for k, (wall, before, after) in enumerate(jumps):
            # The first output stamped in the new loop, by the wall clock after the jump.
            next_cloud = [w for w, s in clouds if w >= wall and s < before]
            next_tf = [w for w, s in map_odom if w >= wall and s < before + MAX_STALENESS_S]
            print('jump %d: clock %.2f -> %.2f s; next filtered cloud after %.2f s, next map -> odom after %.2f s' %
                  (k + 1, before, after, (next_cloud[0] - wall) if next_cloud else -1,
                   (next_tf[0] - wall) if next_tf else -1))
            self.assertTrue(next_cloud and next_cloud[0] - wall <= RECOVERY_S, 'jump %d: no cloud within 2 s' % (k + 1))
            self.assertTrue(next_tf and next_tf[0] - wall <= RECOVERY_S, 'jump %d: no map -> odom within 2 s' % (k + 1))

        # Between jumps, map -> odom stamps increase strictly and keep up with the clock.
        bounds = [(0.0, float('inf'))] + [(w, after) for w, _, after in jumps] + [(float('inf'), 0.0)]
        for (lo, loop_start), (hi, _) in zip(bounds, bounds[1:]):
            stamps = [s for w, s in map_odom if lo <= w < hi]
            # Broadcasts in flight at the jump still carry the old loop's time.
            while stamps and stamps[0] > loop_start + 1.0:
                stamps.pop(0)
            self.assertTrue(all(b > a for a, b in zip(stamps, stamps[1:])),
                            'map -> odom stamps not increasing between jumps: %s' % stamps)
        # Lag: the clock when a broadcast arrived, less its stamp (negative while future-dated), away from jumps.
        clock_walls = [w for w, _ in clock]
        lags = [clock[bisect.bisect_right(clock_walls, wall) - 1][1] - stamp for wall, stamp in map_odom
                if wall > clock_walls[0] and all(abs(wall - w) > 0.5 for w, _, _ in jumps)]
        worst = max(lags)
        print('map -> odom at most %.3f s behind the clock (negative: ahead)' % worst)
        self.assertLessEqual(worst, MAX_STALENESS_S, 'map -> odom stale')
        os.remove(bag)


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == PROBE:
        probe(sys.argv[2], int(sys.argv[3]))
    else:
        import rostest
        rostest.rosrun('trinocular_nbv', 'clock_loop_check', ClockLoopCheck)
