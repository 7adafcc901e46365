#!/usr/bin/python3
"""Feeds synthetic local maps to the mapping nodelet and checks the grid, every output and service."""
import os
import shutil
import tempfile
import threading
import unittest

import numpy as np
import rospy
import rostest
import yaml
from nav_msgs.msg import GridCells
from sensor_msgs.msg import PointCloud2
from std_srvs.srv import Trigger
from trinocular_nbv.srv import SaveMap
from visualization_msgs.msg import Marker, MarkerArray

from cloud_util import cloud_to_array, wait_for
from map_util import (EMPTY, OCCUPIED, UNSEEN, MappingWatch, PairPublisher, as_array, cell_of, make_local_map,
                      make_report, same_grid, state, state_at, wall_view)


class TopicLog:
    """Every message of a topic, found by stamp."""

    def __init__(self, topic, msg_type):
        self.lock = threading.Lock()
        self.msgs = []
        self.sub = rospy.Subscriber(topic, msg_type, self._on_msg, queue_size=20)

    def _on_msg(self, msg):
        with self.lock:
            self.msgs.append(msg)

    def at(self, stamp, timeout_s=5.0, stamp_of=lambda m: m.header.stamp):
        def find():
            with self.lock:
                return next((m for m in self.msgs if stamp_of(m) == stamp), None)
        return wait_for(find, timeout_s)

    def latest(self):
        with self.lock:
            return self.msgs[-1] if self.msgs else None


class MappingTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.watch = MappingWatch()
        cls.pairs = PairPublisher()
        cls.cloud = TopicLog('/octomap_cloud', PointCloud2)
        cls.voxels = TopicLog('/octomap_voxels', MarkerArray)
        cls.boundary = TopicLog('/occlusion_boundary', GridCells)
        cls.boundary_markers = TopicLog('/occlusion_boundary_markers', Marker)
        rospy.wait_for_service('/static_map', timeout=30.0)
        assert wait_for(cls.pairs.connected, 30.0), 'the mapping nodelet did not subscribe'
        assert wait_for(lambda: cls.cloud.sub.get_num_connections() > 0 and
                        cls.boundary.sub.get_num_connections() > 0, 10.0), 'optional outputs not connected'
        cls.save = rospy.ServiceProxy('/mapping/save_map', SaveMap)
        cls.reset = rospy.ServiceProxy('/mapping/reset_map', Trigger)
        cls.tmp = tempfile.mkdtemp(prefix='mapping_check_')

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_1_first_local_map(self):
        initial = wait_for(self.watch.latest_map, 5.0)
        self.assertIsNotNone(initial, 'no latched map at start')
        self.assertTrue(all(v == UNSEEN for v in initial.data), 'the initial map is not all unseen')
        self.assertEqual(initial.header.frame_id, 'map')

        t = rospy.Time.now()
        self.pairs.publish(make_local_map([wall_view()], t), make_report(t))
        grid = self.watch.map_at(t)
        self.assertIsNotNone(grid, 'no map after an accepted pair')
        type(self).first_map = grid
        self.assertEqual(grid.header.frame_id, 'map')

        # Occupied along the wall, free in front of it, unseen behind it and outside the view.
        for y in np.linspace(-0.9, 0.9, 19):
            near_wall = [state_at(grid, x, y) for x in (1.975, 2.025, 2.075)]
            self.assertIn(OCCUPIED, near_wall, 'no occupied cell at the wall, y = %.2f' % y)
        for x in np.arange(0.3, 1.8, 0.05):
            self.assertEqual(state_at(grid, x, 0.0), EMPTY, 'cell at x = %.2f on the axis is not free' % x)
            self.assertEqual(state_at(grid, x, 0.3 * x), EMPTY, 'cell at x = %.2f inside the view not free' % x)
        for x, y in [(2.5, 0.0), (3.0, 0.5), (4.0, -0.5), (0.0, 3.0), (-2.0, 0.0), (1.0, -2.0)]:
            self.assertEqual(state_at(grid, x, y), UNSEEN, '(%.1f, %.1f) should be unseen' % (x, y))
        values = as_array(grid)
        self.assertTrue(set(np.unique(values)) <= {UNSEEN, EMPTY, OCCUPIED})

        # map_metadata describes the map; map_updates turns the initial map into this one.
        meta = wait_for(lambda: next((m for m in reversed(self.watch.metadata)
                                      if m.width == grid.info.width and m.map_load_time == grid.info.map_load_time),
                                     None), 5.0)
        self.assertIsNotNone(meta, 'no map_metadata')
        self.assertEqual(meta, grid.info)
        update = self.watch.update_at(t)
        self.assertIsNotNone(update, 'no map_updates for the insertion')
        self.assertGreater(update.width * update.height, 0)
        patched = as_array(initial).copy()
        patched[update.y:update.y + update.height, update.x:update.x + update.width] = \
            np.array(update.data, dtype=np.int8).reshape(update.height, update.width)
        np.testing.assert_array_equal(patched, values)

        # The occlusion boundary: free cells with an unseen 4-neighbour.
        boundary = self.boundary.at(t)
        self.assertIsNotNone(boundary, 'no occlusion_boundary')
        self.assertGreater(len(boundary.cells), 10)
        self.assertAlmostEqual(boundary.cell_width, grid.info.resolution, places=6)
        for c in boundary.cells:
            ix, iy = cell_of(grid, c.x, c.y)
            self.assertEqual(state(grid, ix, iy), EMPTY, 'boundary cell (%d, %d) is not free' % (ix, iy))
            neighbours = [state(grid, ix + dx, iy + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))]
            self.assertIn(UNSEEN, neighbours, 'boundary cell (%d, %d) has no unseen neighbour' % (ix, iy))
        # Every such cell is on the boundary.
        free = np.argwhere(values == EMPTY)
        expected = sum(1 for iy, ix in free if UNSEEN in [state(grid, ix + dx, iy + dy)
                                                          for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))])
        self.assertEqual(len(boundary.cells), expected)
        markers = self.boundary_markers.at(t)
        self.assertIsNotNone(markers, 'no occlusion_boundary_markers')
        self.assertEqual(markers.type, Marker.CUBE_LIST)
        self.assertEqual(len(markers.points), len(boundary.cells))

        # static_map serves the same grid.
        self.assertTrue(same_grid(self.watch.static_map().map, grid))

        # The voxels: on the wall or on the floor, and the wall is there.
        cloud = self.cloud.at(t)
        self.assertIsNotNone(cloud, 'no octomap_cloud')
        self.assertEqual(cloud.header.frame_id, 'map')
        xyz = cloud_to_array(cloud)
        self.assertGreater(len(xyz), 100)
        on_wall = (np.abs(xyz['x'] - 2.0) < 0.1) & (xyz['z'] > 0.25) & (xyz['z'] < 1.55)
        on_floor = np.abs(xyz['z']) < 0.1
        self.assertGreater(on_wall.sum(), 100, 'no voxels near the wall at x = 2')
        self.assertTrue((on_wall | on_floor).all(), 'voxels off the wall and the floor')
        voxels = self.voxels.at(t, stamp_of=lambda m: m.markers[0].header.stamp)
        self.assertIsNotNone(voxels, 'no octomap_voxels')
        self.assertEqual(len(voxels.markers), 1)
        self.assertEqual(voxels.markers[0].type, Marker.CUBE_LIST)
        self.assertEqual(len(voxels.markers[0].points), len(xyz))
        self.assertEqual(len(voxels.markers[0].colors), len(xyz))

    def test_2_save_map(self):
        grid = self.watch.static_map().map
        basename = os.path.join(self.tmp, 'saved_map')
        res = self.save(basename=basename)
        self.assertTrue(res.success, res.message)
        for ext in ('.yaml', '.pgm', '.bt'):
            self.assertTrue(os.path.isfile(basename + ext), basename + ext + ' missing')
        with open(basename + '.yaml') as f:
            meta = yaml.safe_load(f)
        self.assertEqual(meta['image'], 'saved_map.pgm')
        self.assertAlmostEqual(meta['resolution'], grid.info.resolution, places=6)
        self.assertAlmostEqual(meta['origin'][0], grid.info.origin.position.x, places=5)
        self.assertAlmostEqual(meta['origin'][1], grid.info.origin.position.y, places=5)
        with open(basename + '.pgm', 'rb') as f:
            data = f.read()
        header = data.split(maxsplit=4)
        self.assertEqual(header[0], b'P5')
        w, h = int(header[1]), int(header[2])
        self.assertEqual((w, h), (grid.info.width, grid.info.height))
        pixels = np.frombuffer(data[-w * h:], dtype=np.uint8).reshape(h, w)
        self.assertTrue(set(np.unique(pixels)) <= {0, 205, 254}, 'pgm values other than 0/205/254')
        # Image row 0 is the top of the map.
        expected = np.select([as_array(grid) == UNSEEN, as_array(grid) == EMPTY], [205, 254], 0)[::-1]
        np.testing.assert_array_equal(pixels, expected)
        with open(basename + '.bt', 'rb') as f:
            self.assertTrue(f.read(40).startswith(b'# Octomap OcTree binary file'))

        refused = self.save(basename=os.path.join(self.tmp, '..', 'escape'))
        self.assertFalse(refused.success)
        self.assertIn('refused', refused.message)

    def test_3_rejected_pair_leaves_the_map(self):
        before = self.watch.static_map().map
        t = rospy.Time.now()
        self.pairs.publish(make_local_map([wall_view(wall_x=1.0)], t),
                           make_report(t, accepted=False, x=-3.0, reason='too few matches (test)'))
        self.assertIsNotNone(self.watch.log_containing('not inserted: too few matches (test)'),
                             'no log of the rejected pair')
        self.assertTrue(self.watch.wait_value('rejected by the localization', 1), 'rejection not counted')
        self.assertIsNone(self.watch.map_at(t, 1.0), 'a map was published for a rejected pair')
        self.assertTrue(same_grid(self.watch.static_map().map, before), 'a rejected pair changed the map')

    def test_4_growth_keeps_the_old_cells(self):
        before = self.watch.static_map().map
        t = rospy.Time.now()
        # The local frame 6 m along x: the view from (6, 0) sees a wall at x = 8, beyond the initial +-5 m.
        self.pairs.publish(make_local_map([wall_view()], t), make_report(t, x=6.0))
        grid = self.watch.map_at(t)
        self.assertIsNotNone(grid, 'no map after the far local map')
        self.assertGreater(grid.info.width, before.info.width)
        self.assertGreaterEqual(grid.info.height, before.info.height)
        self.assertIsNone(self.watch.update_at(t, 1.0), 'map_updates sent although the grid grew')
        self.assertIn(OCCUPIED, [state_at(grid, x, 0.0) for x in (7.975, 8.025, 8.075)])
        self.assertEqual(state_at(grid, 7.0, 0.0), EMPTY)
        old = as_array(before)
        res, ox, oy = before.info.resolution, before.info.origin.position.x, before.info.origin.position.y
        for iy, ix in np.argwhere(old != UNSEEN):
            x, y = ox + (ix + 0.5) * res, oy + (iy + 0.5) * res
            self.assertEqual(state_at(grid, x, y), old[iy, ix], 'cell at (%.3f, %.3f) changed' % (x, y))
        self.assertGreater(int((as_array(grid) != UNSEEN).sum()), int((old != UNSEEN).sum()))

    def test_5_reset_forgets_everything(self):
        res = self.reset()
        self.assertTrue(res.success, res.message)
        grid = self.watch.static_map().map
        self.assertTrue(all(v == UNSEEN for v in grid.data), 'cells left after reset')
        self.assertEqual(grid.info.width, 200)  # the initial +-5 m at 0.05 m
        latest = wait_for(lambda: self.watch.latest_map() if same_grid(self.watch.latest_map(), grid) else None, 5.0)
        self.assertIsNotNone(latest, 'the reset map was not published')
        self.assertIsNotNone(wait_for(lambda: self.cloud.latest() if self.cloud.latest().width == 0 else None, 5.0),
                             'octomap_cloud not emptied by the reset')


if __name__ == '__main__':
    rospy.init_node('mapping_check')
    rostest.rosrun('trinocular_nbv', 'mapping', MappingTest)
