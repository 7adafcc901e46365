#!/usr/bin/python3
"""Feeds faulty local maps to the mapping nodelet on a simulated clock driven by this test: each fault is
dropped with a diagnostic and leaves the map as it was, time going backwards resets the maps, impossible
parameters stop an instance with a FATAL while the manager stays up."""
import math
import threading
import time
import unittest

import numpy as np
import rosgraph
import rospy
import rostest
from nodelet.srv import NodeletLoad, NodeletUnload
from rosgraph_msgs.msg import Clock, Log
from std_srvs.srv import Trigger

from cloud_util import wait_for
from fault_util import manager_alive
from map_util import (EMPTY, OCCUPIED, UNSEEN, MappingWatch, PairPublisher, as_array, make_local_map, make_report,
                      same_grid, state_at, wall_near, wall_view)


class BadInputMappingTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.clock_lock = threading.Lock()
        cls.clock = rospy.Time(100)
        cls.clock_pub = rospy.Publisher('/clock', Clock, queue_size=1)
        cls.clock_thread = threading.Thread(target=cls._drive_clock, daemon=True)
        cls.clock_thread.start()
        cls.watch = MappingWatch()
        cls.pairs = PairPublisher()
        assert wait_for(cls.pairs.connected, 30.0), 'the mapping nodelet did not subscribe'
        cls.reset = rospy.ServiceProxy('/mapping/reset_map', Trigger)
        cls.set_clock(rospy.Time(100))
        cls.last_stamp = rospy.Time(100)

    @classmethod
    def _drive_clock(cls):
        while not rospy.is_shutdown():
            with cls.clock_lock:
                now = cls.clock
            cls.clock_pub.publish(Clock(clock=now))
            time.sleep(0.02)

    @classmethod
    def set_clock(cls, stamp):
        """Sets the simulated clock and waits until the manager runs on it (its diagnostics carry the stamp)."""
        with cls.clock_lock:
            cls.clock = stamp
        assert wait_for(lambda: stamp in cls.watch.diagnostic_stamps, 10.0), 'the manager did not see the clock'

    def next_stamp(self):
        type(self).last_stamp = self.last_stamp + rospy.Duration(1.0)
        return self.last_stamp

    def insert(self, views, **report):
        """Publishes an accepted pair stamped after the previous one; returns the map it produced."""
        t = self.next_stamp()
        self.pairs.publish(make_local_map(views, t), make_report(t, **report))
        grid = self.watch.map_at(t)
        self.assertIsNotNone(grid, 'no map for a valid local map at %.1f' % t.to_sec())
        return grid

    def assert_dropped(self, name, local_map, report, words):
        """The pair gives no map, a diagnostic names the fault, the map is unchanged, the manager lives."""
        before = self.watch.static_map().map
        maps = self.watch.map_count()
        self.watch.clear()
        self.pairs.publish(local_map, report)
        self.assertTrue(self.watch.wait_status_message(words), '%s: no diagnostic naming "%s"' % (name, words))
        self.assertFalse(wait_for(lambda: self.watch.map_count() > maps, 0.5), '%s: a map was published' % name)
        self.assertTrue(same_grid(self.watch.static_map().map, before), '%s: the map changed' % name)
        self.assertIsNotNone(manager_alive(), '%s: the manager died' % name)
        rospy.loginfo('%s: dropped, diagnostic "%s"', name, self.watch.status.message)

    def test_1_empty_local_maps_change_nothing(self):
        self.insert([wall_view()])
        t = self.next_stamp()
        self.assert_dropped('no views', make_local_map([], t), make_report(t), 'empty local map')
        t = self.next_stamp()
        self.assert_dropped('a view without points', make_local_map([((0, 0, 0.9), np.zeros((0, 3)))], t),
                            make_report(t), 'empty local map')
        t = self.next_stamp()
        self.assert_dropped('only NaN points', make_local_map([((0, 0, 0.9), np.full((300, 3), np.nan))], t),
                            make_report(t), 'empty local map')
        self.insert([wall_view()])

    def test_2_nan_points_are_dropped_and_the_rest_inserted(self):
        self.assertTrue(self.reset().success)
        origin, points = wall_view()
        points = points.copy()
        points[::3] = np.nan
        points[1::7, 0] = np.inf
        bad = int((~np.isfinite(points).all(axis=1)).sum())
        self.watch.clear()
        grid = self.insert([(origin, points)])
        self.assertIsNotNone(self.watch.log_containing('dropped %d NaN or infinite points' % bad, Log.WARN),
                             'no warning counting the NaN points')
        self.assertTrue(set(np.unique(as_array(grid))) <= {UNSEEN, EMPTY, OCCUPIED})
        for y in np.linspace(-0.9, 0.9, 7):
            self.assertTrue(wall_near(grid, 2.0, y), 'no wall at (2, %.2f)' % y)
        for x in np.arange(0.3, 1.8, 0.1):
            self.assertEqual(state_at(grid, x, 0.0), EMPTY)
        self.assertEqual(state_at(grid, 3.0, 0.0), UNSEEN)

    def test_3_malformed_pairs_are_dropped(self):
        t = self.next_stamp()
        msg = make_local_map([wall_view(), wall_view(wall_x=2.5)], t)
        msg.view_offsets[1] = msg.cloud.width + 10
        self.assert_dropped('view offset beyond the cloud', msg, make_report(t), 'bad local map')

        t = self.next_stamp()
        msg = make_local_map([wall_view(), wall_view(wall_x=2.5)], t)
        msg.view_origins.pop()
        self.assert_dropped('one origin missing', msg, make_report(t), 'bad local map')

        t = self.next_stamp()
        msg = make_local_map([wall_view()], t)
        msg.cloud.data = msg.cloud.data[:-5]
        self.assert_dropped('cloud data too short', msg, make_report(t), 'bad local map')

        t = self.next_stamp()
        report = make_report(t)
        report.header.frame_id = 'odom'
        self.assert_dropped('report in the wrong frame', make_local_map([wall_view()], t), report,
                            'bad registration report')

        t = self.next_stamp()
        report = make_report(t)
        report.pose.pose.position.x = float('nan')
        self.assert_dropped('report pose NaN', make_local_map([wall_view()], t), report, 'bad registration report')

        t = self.next_stamp()
        self.watch.clear()
        self.assert_dropped('registered 5 km away', make_local_map([wall_view()], t), make_report(t, x=5000.0),
                            "beyond the maps' extent")
        self.assertIsNotNone(self.watch.log_containing('skipped 1 of 1 frames in the grid', Log.WARN),
                             'no warning counting the skipped frames')

        # A valid pair afterwards is inserted.
        self.insert([wall_view()])

    def test_4_a_duplicate_pair_is_dropped(self):
        self.insert([wall_view()])
        t = self.last_stamp
        self.assert_dropped('duplicate', make_local_map([wall_view(wall_x=1.0)], t), make_report(t),
                            'duplicate local map')

    def test_5_a_stamp_before_the_last_resets_the_maps(self):
        self.assertTrue(wall_near(self.insert([wall_view()]), 2.0))
        self.watch.clear()
        t = self.last_stamp - rospy.Duration(5.0)
        # Facing the other way: a wall at x = -2 in the map frame.
        self.pairs.publish(make_local_map([wall_view()], t), make_report(t, yaw=math.pi))
        self.assertIsNotNone(self.watch.log_containing('time went backwards', Log.WARN), 'no warning')
        grid = self.watch.map_at(t)
        self.assertIsNotNone(grid, 'the local map after the jump was not inserted')
        self.assertTrue(wall_near(grid, -2.05), 'no wall at x = -2')
        self.assertEqual(state_at(grid, -1.0, 0.0), EMPTY)
        for x in (1.0, 1.975, 2.025, 2.075):
            self.assertEqual(state_at(grid, x, 0.0), UNSEEN, 'the old map survived the reset at x = %.3f' % x)
        self.assertTrue(self.watch.wait_value('resets for time going backwards', 1))
        type(self).last_stamp = t

    def test_6_the_clock_jumping_back_resets_the_maps(self):
        self.assertTrue(wall_near(self.insert([wall_view()], yaw=math.pi), -2.05))
        self.set_clock(self.clock - rospy.Duration(50.0))
        self.watch.clear()
        grid = self.insert([wall_view()])  # stamped after the last one: only the clock went back
        self.assertIsNotNone(self.watch.log_containing('clock jumped back', Log.WARN), 'no warning')
        self.assertTrue(wall_near(grid, 2.0), 'no wall at x = 2')
        for x in (-1.0, -1.975, -2.025, -2.075):
            self.assertEqual(state_at(grid, x, 0.0), UNSEEN, 'the old map survived the reset at x = %.3f' % x)
        self.assertTrue(self.watch.wait_value('resets for time going backwards', 2))

    def test_7_invalid_parameters_are_fatal(self):
        load = rospy.ServiceProxy('/trinocular_manager/load_nodelet', NodeletLoad)
        unload = rospy.ServiceProxy('/trinocular_manager/unload_nodelet', NodeletUnload)
        master = rosgraph.Master('/bad_input_mapping_check')
        cases = [('bad_zero', {'resolution_m': 0.0}, 'resolution_m'),
                 ('bad_negative', {'resolution_m': -0.05}, 'resolution_m'),
                 ('bad_band', {'min_obstacle_height_m': 1.0, 'max_obstacle_height_m': 0.5}, 'min_obstacle_height_m'),
                 ('bad_voxel', {'voxel/resolution_m': 0.0}, '/bad_voxel/mapping/voxel: resolution_m'),
                 ('bad_frame', {'map_frame': '/map'}, '~map_frame'),
                 ('bad_basename', {'map_basename': '../map'}, '~map_basename'),
                 ('bad_queue', {'queue_size': 0}, '~queue_size')]
        for ns, params, words in cases:
            name = '/%s/mapping' % ns
            for key, value in params.items():
                rospy.set_param(name + '/' + key, value)
            self.watch.clear()
            self.assertTrue(load(name=name, type='trinocular_nbv/mapping', remap_source_args=[], remap_target_args=[],
                                 my_argv=[], bond_id='').success, '%s: load failed' % ns)
            log = self.watch.log_containing('mapping not started', Log.FATAL)
            self.assertIsNotNone(log, '%s: no FATAL' % ns)
            self.assertIn(words, log.msg)
            publishers, _, services = master.getSystemState()
            self.assertFalse([t for t, _ in publishers if t.startswith('/' + ns + '/')], '%s advertised' % ns)
            self.assertFalse([s for s, _ in services if s.startswith('/' + ns + '/')], '%s offers services' % ns)
            self.assertIsNotNone(manager_alive(), '%s: the manager died' % ns)
            self.assertTrue(unload(name=name).success)
        # The valid instance still maps.
        self.insert([wall_view()])

    def test_8_voxel_outputs_can_be_switched_off(self):
        load = rospy.ServiceProxy('/trinocular_manager/load_nodelet', NodeletLoad)
        unload = rospy.ServiceProxy('/trinocular_manager/unload_nodelet', NodeletUnload)
        rospy.set_param('/no_voxels/mapping/publish_voxels', False)
        self.assertTrue(load(name='/no_voxels/mapping', type='trinocular_nbv/mapping', remap_source_args=[],
                             remap_target_args=[], my_argv=[], bond_id='').success)
        master = rosgraph.Master('/bad_input_mapping_check')

        def published():
            return {t for t, _ in master.getSystemState()[0] if t.startswith('/no_voxels/')}
        topics = wait_for(lambda: published() if '/no_voxels/map' in published() else None, 5.0)
        self.assertIsNotNone(topics, 'the instance without voxels does not publish its map')
        self.assertIn('/no_voxels/occlusion_boundary', topics)
        self.assertNotIn('/no_voxels/octomap_cloud', topics)
        self.assertNotIn('/no_voxels/octomap_voxels', topics)
        self.assertTrue(unload(name='/no_voxels/mapping').success)


if __name__ == '__main__':
    rospy.init_node('bad_input_mapping_check')
    rostest.rosrun('trinocular_nbv', 'bad_input_mapping', BadInputMappingTest)
