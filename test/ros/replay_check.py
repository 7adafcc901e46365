#!/usr/bin/python3
"""Record and replay. Live (this test's graph): an exploration with a view budget while launch/record.launch
records; its last /map is kept. Replay: launch/playback.launch on the bag, started paused on a ROS master of
its own (the live graph still drives /clock here); a probe (this file with --probe, on that master) starts the
player and keeps the last /map. The two maps must have the same size and origin within a cell, agree on the
cells both know and know mostly the same cells. Both maps are saved as PGM next to the test results.

With --probe OUT EXPECTED_MAPS this file is the probe: it runs under the playback's ROS_MASTER_URI, writes
the replayed map and the registration count to OUT (JSON) and exits."""
import json
import os
import sys
import time
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import wait_for  # noqa: E402
from playback_util import inbound_topics, run_playback_probe  # noqa: E402

PROBE = '--probe'


def grid_dict(msg):
    """The fields of a nav_msgs/OccupancyGrid that the comparison needs, JSON-ready."""
    return {'resolution': msg.info.resolution, 'width': msg.info.width, 'height': msg.info.height,
            'origin': [msg.info.origin.position.x, msg.info.origin.position.y],
            'stamp': msg.header.stamp.to_sec(), 'data': list(msg.data)}


def views_of(local_map):
    """(stamp [s], points of each view) of a trinocular_nbv/LocalMap, for the report."""
    offsets = list(local_map.view_offsets) + [local_map.cloud.width * local_map.cloud.height]
    return round(local_map.header.stamp.to_sec(), 3), [int(b - a) for a, b in zip(offsets, offsets[1:])]


def record_skew_s(bag_path):
    """Largest difference [s] between a joint_states or acquire_view goal message's bag time (the recorder's clock
    when it came) and its stamp."""
    import rosbag
    with rosbag.Bag(bag_path) as bag:
        return max(abs((t - msg.header.stamp).to_sec())
                   for _, msg, t in bag.read_messages(topics=['/joint_states', '/acquire_view/goal']))


def cells(grid):
    return np.asarray(grid['data'], dtype=np.int16).reshape(grid['height'], grid['width'])


def compare(a, b):
    """(agreement among the cells both maps know, share of the cells known in either map that both know, cells
    known in either, offset of b's origin in cells) of two grids of one resolution; b's cells are shifted onto
    a's by the whole-cell offset of the origins. A cloud triangulated from another frame of the same view adds
    or misses a ray's end at the edge of what was seen (a known cell against an unknown one); a pipeline that
    went wrong contradicts the other map (free against occupied)."""
    res = a['resolution']
    dx = int(round((b['origin'][0] - a['origin'][0]) / res))
    dy = int(round((b['origin'][1] - a['origin'][1]) / res))
    ca, cb = cells(a), cells(b)
    # Both on a common canvas covering the two, unknown (-1) elsewhere.
    x0, y0 = min(0, dx), min(0, dy)
    w = max(a['width'], dx + b['width']) - x0
    h = max(a['height'], dy + b['height']) - y0
    pa = np.full((h, w), -1, dtype=np.int16)
    pb = np.full((h, w), -1, dtype=np.int16)
    pa[-y0:-y0 + a['height'], -x0:-x0 + a['width']] = ca
    pb[dy - y0:dy - y0 + b['height'], dx - x0:dx - x0 + b['width']] = cb
    known = (pa >= 0) | (pb >= 0)
    both = (pa >= 0) & (pb >= 0)
    n_known, n_both = int(known.sum()), int(both.sum())
    agreement = float((pa[both] == pb[both]).sum()) / n_both if n_both else 0.0
    overlap = float(n_both) / n_known if n_known else 0.0
    return agreement, overlap, n_known, (dx, dy)


def save_pgm(grid, path):
    """map_server's trinary PGM (free 254, occupied 0, unknown 205), row 0 at the top."""
    c = cells(grid)[::-1]
    image = np.full(c.shape, 205, dtype=np.uint8)
    image[c == 0] = 254
    image[c >= 65] = 0
    with open(path, 'wb') as f:
        f.write(b'P5\n%d %d\n255\n' % (c.shape[1], c.shape[0]))
        f.write(image.tobytes())


def probe(out_path, expected_maps):
    """On the playback's master: starts the paused player, waits for its end and the last map, writes OUT."""
    import rosgraph
    import rospy
    from nav_msgs.msg import OccupancyGrid
    from std_srvs.srv import SetBool
    from trinocular_nbv.msg import LocalMap, RegistrationReport

    rospy.init_node('replay_probe', disable_signals=True)
    maps, reports, local_maps = [], [], []
    rospy.Subscriber('/map', OccupancyGrid, maps.append, queue_size=5)
    rospy.Subscriber('/local_map', LocalMap, lambda m: local_maps.append(views_of(m)), queue_size=5)
    rospy.Subscriber('/registration_report', RegistrationReport, reports.append, queue_size=5)
    master = rosgraph.Master('/replay_probe')

    def node_alive(node):
        try:
            master.lookupNode(node)
            return True
        except rosgraph.MasterError:
            return False

    result = {'error': None}
    try:
        # The pipeline is up when it is connected to the (paused) player and the mapping published its first map;
        # a goal sent before the connection would be lost.
        def connected():
            return ({'/acquire_view/goal', '/trinocular/projector_info', '/tf_static'} <=
                    inbound_topics(master, '/trinocular_manager') and
                    '/tf_recorded' in inbound_topics(master, '/tf_remove_frames'))
        if not wait_for(lambda: connected() and maps, 120.0, 0.5):
            raise RuntimeError('the playback pipeline did not come up')
        rospy.wait_for_service('/player/pause_playback', 60.0)
        rospy.ServiceProxy('/player/pause_playback', SetBool)(False)
        started = time.monotonic()
        if not wait_for(lambda: not node_alive('/player'), 300.0, 0.5):
            raise RuntimeError('the player did not end within 300 s')
        result['play_wall_s'] = time.monotonic() - started
        # The last sweep's local map is registered and inserted after its last cloud; the map settles.
        wait_for(lambda: len(reports) >= expected_maps, 20.0, 0.2)
        count = len(maps)
        while wait_for(lambda: len(maps) > count, 3.0, 0.2):
            count = len(maps)
    except Exception as e:  # reported to the test, which fails on it
        result['error'] = str(e)
    result['local_maps'] = local_maps
    result['reports'] = len(reports)
    result['accepted'] = sum(1 for r in reports if r.accepted)
    result['grid'] = grid_dict(maps[-1]) if maps else None
    with open(out_path, 'w') as f:
        json.dump(result, f)
    rospy.signal_shutdown('done')


class ReplayCheck(unittest.TestCase):
    def test_replayed_map_matches_the_live_one(self):
        import actionlib
        import rosgraph
        import rosnode
        import rospkg
        import rospy
        from nav_msgs.msg import OccupancyGrid
        from trinocular_nbv.msg import ExploreAction, ExploreGoal, ExploreResult, LocalMap, RegistrationReport

        rospy.init_node('replay_check')
        bag = rospy.get_param('~bag')
        max_views = rospy.get_param('~max_views', 2)
        rate = rospy.get_param('~rate', 1.0)
        min_agreement = rospy.get_param('~min_agreement', 0.99)
        min_overlap = rospy.get_param('~min_overlap', 0.9)
        min_known = rospy.get_param('~min_known_cells', 2000)
        tolerance = rospy.get_param('~size_tolerance_cells', 1)
        artifacts = rospy.get_param('~artifact_dir', os.path.join(rospkg.get_test_results_dir(), 'trinocular_nbv'))
        os.makedirs(artifacts, exist_ok=True)
        wall_start = time.monotonic()

        # Live: the recorder must be connected to every topic before the first sweep is asked for.
        maps, reports, local_maps = [], [], []
        rospy.Subscriber('/map', OccupancyGrid, maps.append, queue_size=5)
        rospy.Subscriber('/registration_report', RegistrationReport, reports.append, queue_size=5)
        rospy.Subscriber('/local_map', LocalMap, lambda m: local_maps.append(views_of(m)), queue_size=5)
        client = actionlib.SimpleActionClient('explore', ExploreAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(90.0)), 'no explore action')
        master = rosgraph.Master('/replay_check')
        recorded = {'/acquire_view/goal', '/trinocular/left/image_raw', '/trinocular/right/image_raw',
                    '/trinocular/left/camera_info', '/trinocular/right/camera_info', '/trinocular/projector_info',
                    '/joint_states', '/odom', '/tf', '/tf_static', '/initialpose'}
        self.assertTrue(wait_for(lambda: recorded <= inbound_topics(master, '/record'), 60.0, 0.5),
                        'the recorder is not connected to %s' % sorted(recorded - inbound_topics(master, '/record')))
        self.assertTrue(wait_for(lambda: maps, 60.0), 'no live map')

        client.send_goal(ExploreGoal(max_views=max_views))
        self.assertTrue(client.wait_for_result(rospy.Duration(240.0)), 'the exploration did not end')
        result = client.get_result()
        self.assertEqual(result.reason, ExploreResult.VIEW_BUDGET, result.message)
        self.assertEqual(result.views, max_views)
        # The last local map is registered and inserted after the sweep's result.
        self.assertTrue(wait_for(lambda: len(reports) >= max_views, 30.0), '%d reports' % len(reports))
        self.assertTrue(wait_for(lambda: not reports[-1].accepted or maps[-1].header.stamp == reports[-1].header.stamp,
                                 30.0), 'no map of the last local map')
        live = grid_dict(maps[-1])
        live_accepted = sum(1 for r in reports if r.accepted)
        live_wall_s = time.monotonic() - wall_start

        # The recorder closes the bag on shutdown; the live chain stops so that the replay has the cores.
        rosnode.kill_nodes(['/record'])
        self.assertTrue(wait_for(lambda: os.path.exists(bag) and not os.path.exists(bag + '.active'), 60.0, 0.5),
                        'the bag %s was not closed' % bag)
        rosnode.kill_nodes(['/trinocular_manager'])
        # rosbag play keeps the recorder's receive times; a starved recorder reorders head motion and goals.
        skew_s = record_skew_s(bag)
        self.assertLessEqual(skew_s, rospy.get_param('~max_record_skew_s', 0.5),
                             'bag times off the stamps by %.2f s: the bag is out of order (recorder starved?)' % skew_s)

        # Replay on a master of its own.
        probe_out = os.path.join(artifacts, 'replay_probe.json')
        replay_start = time.monotonic()
        replay = run_playback_probe(['bag:=' + bag, 'paused:=true', 'start_delay_s:=1.0', 'rate:=%s' % rate],
                                    [os.path.abspath(__file__), PROBE, probe_out, str(max_views)], probe_out,
                                    os.path.join(artifacts, 'replay_playback.log'), 420)
        replay_wall_s = time.monotonic() - replay_start

        self.assertIsNone(replay['error'], replay['error'])
        self.assertIsNotNone(replay['grid'], 'no replayed map')
        save_pgm(live, os.path.join(artifacts, 'replay_live_map.pgm'))
        save_pgm(replay['grid'], os.path.join(artifacts, 'replay_replayed_map.pgm'))
        agreement, overlap, known, offset = compare(live, replay['grid'])
        print('live: %d local maps (%d accepted), %dx%d cells, %.1f s wall, record skew %.3f s; '
              'replay: %d local maps (%d accepted), %dx%d cells, %.1f s wall (player %.1f s at rate %.2f); '
              'origin offset %s cells; %d cells known, %.4f of them in both maps, which agree on %.4f; maps in %s' %
              (len(reports), live_accepted, live['width'], live['height'], live_wall_s, skew_s, replay['reports'],
               replay['accepted'], replay['grid']['width'], replay['grid']['height'], replay_wall_s,
               replay.get('play_wall_s', -1.0), rate, offset, known, overlap, agreement, artifacts))
        # The views' capture stamps and points tell a view taken from another frame (the head elsewhere).
        print('local maps (stamp, points per view): live %s; replay %s' % (local_maps, replay['local_maps']))
        self.assertEqual(replay['accepted'], live_accepted, 'local maps inserted on replay and live')
        self.assertAlmostEqual(replay['grid']['resolution'], live['resolution'], places=6)
        self.assertLessEqual(abs(replay['grid']['width'] - live['width']), tolerance)
        self.assertLessEqual(abs(replay['grid']['height'] - live['height']), tolerance)
        self.assertLessEqual(max(abs(offset[0]), abs(offset[1])), tolerance)
        self.assertGreaterEqual(known, min_known, 'too few known cells to compare')
        self.assertGreaterEqual(agreement, min_agreement, 'cells both maps know')
        self.assertGreaterEqual(overlap, min_overlap, 'cells known in either map that both know')
        os.remove(bag)


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == PROBE:
        probe(sys.argv[2], int(sys.argv[3]))
    else:
        import rostest
        rostest.rosrun('trinocular_nbv', 'replay_check', ReplayCheck)
