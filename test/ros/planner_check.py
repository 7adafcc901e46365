#!/usr/bin/python3
"""The planner on a saved partial map: ~plan chooses a view whose footprint lies on known-empty cells,
clear of obstacles, reachable from the robot through known-empty space; the goal, pan command, candidates,
markers and status are published; a malformed map is refused and the last good one kept."""
import math
import os
import sys
import unittest
from collections import deque

import numpy as np
import rospy
import rostest
import tf2_ros
import yaml
from geometry_msgs.msg import Point, PoseStamped, TransformStamped
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import Float64, String
from visualization_msgs.msg import MarkerArray

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import wait_for  # noqa: E402
from trinocular_nbv.msg import ViewCandidateArray  # noqa: E402
from trinocular_nbv.srv import PlanView  # noqa: E402

ROBOT_RADIUS_M = 0.18  # config/planner.yaml


def load_map(yaml_path):
    """A map_server map as an OccupancyGrid (254 free -> 0, 0 occupied -> 100, else unseen -> -1)."""
    with open(yaml_path) as f:
        meta = yaml.safe_load(f)
    with open(os.path.join(os.path.dirname(yaml_path), meta['image']), 'rb') as f:
        header = []
        while len(header) < 4:
            line = f.readline()
            if not line.startswith(b'#'):
                header += line.split()
        width, height = int(header[1]), int(header[2])
        pixels = np.frombuffer(f.read(width * height), dtype=np.uint8).reshape(height, width)
    values = np.full((height, width), -1, dtype=np.int8)
    values[pixels == 254] = 0
    values[pixels == 0] = 100
    grid = OccupancyGrid()
    grid.header.frame_id = 'map'
    grid.info.resolution = meta['resolution']
    grid.info.width, grid.info.height = width, height
    grid.info.origin.position.x, grid.info.origin.position.y = meta['origin'][0], meta['origin'][1]
    grid.info.origin.orientation.w = 1.0
    grid.data = values[::-1].flatten().tolist()  # image row 0 is the map's top row
    return grid


def valid_cells(grid):
    """Cells where the round footprint lies on known-empty cells: an erosion of the free cells."""
    values = np.array(grid.data, dtype=np.int8).reshape(grid.info.height, grid.info.width)
    free = values == 0
    r = int(math.ceil(ROBOT_RADIUS_M / grid.info.resolution))
    valid = free.copy()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            if dx * dx + dy * dy <= (ROBOT_RADIUS_M / grid.info.resolution) ** 2:
                valid &= np.roll(np.roll(free, dy, axis=0), dx, axis=1)
    return valid


class PlannerCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('planner_check')
        cls.grid = load_map(rospy.get_param('~map_yaml'))
        cls.robot = rospy.get_param('~robot')
        cls.received = {}
        for topic, kind in (('/planner/goal', PoseStamped), ('/planner/pan_command', Float64),
                            ('/planner/candidates', ViewCandidateArray), ('/planner/markers', MarkerArray),
                            ('/planner/status', String)):
            rospy.Subscriber(topic, kind, lambda msg, t=topic: cls.received.__setitem__(t, msg))
        cls.map_pub = rospy.Publisher('/map', OccupancyGrid, queue_size=1, latch=True)
        cls.map_pub.publish(cls.grid)
        cls.tf = tf2_ros.StaticTransformBroadcaster()
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = 'map', 'base_link'
        t.transform.translation.x, t.transform.translation.y = cls.robot[0], cls.robot[1]
        t.transform.rotation.z, t.transform.rotation.w = math.sin(cls.robot[2] / 2), math.cos(cls.robot[2] / 2)
        cls.tf.sendTransform(t)
        rospy.wait_for_service('/planner/plan', 30.0)
        cls.plan = rospy.ServiceProxy('/planner/plan', PlanView)

    def plan_when_ready(self):
        response = None
        for _ in range(50):
            response = self.plan()
            if response.message not in ('no map yet',) and not response.message.startswith('no robot pose'):
                break
            rospy.sleep(0.2)
        return response

    def test_1_plans_a_reachable_collision_free_view(self):
        response = self.plan_when_ready()
        self.assertTrue(response.success, response.message)
        self.assertEqual(response.message, 'planned')
        candidates = response.candidates
        self.assertGreaterEqual(candidates.chosen, 0)
        chosen = candidates.candidates[candidates.chosen]
        self.assertFalse(chosen.rejected)
        self.assertGreater(chosen.gain_cells, 0.0)
        kept = [c for c in candidates.candidates if not c.rejected]
        self.assertTrue(all(c.score <= chosen.score for c in kept))
        print('%d candidates, %d kept; chosen (%.2f, %.2f, %.0f deg): A %.0f cells, path %.2f m, score %.3f, '
              'planning %.1f ms' % (len(candidates.candidates), len(kept), chosen.pose.x, chosen.pose.y,
                                   math.degrees(chosen.pose.theta), chosen.gain_cells, chosen.path_length_m,
                                   chosen.score, candidates.planning_time_ms))

        goal = response.goal.pose.position
        self.assertEqual(response.goal.header.frame_id, 'map')
        self.assertAlmostEqual(goal.x, chosen.pose.x, places=6)
        self.assertAlmostEqual(goal.y, chosen.pose.y, places=6)
        info = self.grid.info
        cell = (int(math.floor((goal.y - info.origin.position.y) / info.resolution)),
                int(math.floor((goal.x - info.origin.position.x) / info.resolution)))
        valid = valid_cells(self.grid)
        self.assertTrue(valid[cell], 'the goal footprint is not on known-empty cells')

        # Reachable: 8-connected search over valid cells from the robot's cell.
        start = (int(math.floor((self.robot[1] - info.origin.position.y) / info.resolution)),
                 int(math.floor((self.robot[0] - info.origin.position.x) / info.resolution)))
        seen = {start}
        queue = deque([start])
        while queue and cell not in seen:
            r, c = queue.popleft()
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    n = (r + dr, c + dc)
                    if n not in seen and 0 <= n[0] < valid.shape[0] and 0 <= n[1] < valid.shape[1] and valid[n]:
                        seen.add(n)
                        queue.append(n)
        self.assertIn(cell, seen, 'the goal is not reachable from the robot through known-empty space')

        self.assertTrue(wait_for(lambda: len(self.received) == 5, 5.0), 'missing: %s' % self.received.keys())
        self.assertAlmostEqual(self.received['/planner/pan_command'].data, response.pan_rad)
        self.assertLessEqual(abs(response.pan_rad), 2.7)
        self.assertEqual(self.received['/planner/status'].data, 'planned')
        self.assertEqual(len(self.received['/planner/candidates'].candidates), len(candidates.candidates))
        markers = self.received['/planner/markers'].markers
        self.assertEqual(markers[0].action, markers[0].DELETEALL, 'stale markers are cleared first')
        namespaces = {m.ns for m in markers[1:]}
        self.assertTrue({'candidates', 'chosen_view', 'boundary_segments'} <= namespaces, namespaces)
        self.assertLessEqual(sum(1 for m in markers if m.ns == 'candidates'), 300)

    def test_2_a_malformed_map_is_refused_and_the_last_good_one_kept(self):
        bad = load_map(rospy.get_param('~map_yaml'))
        bad.data = bad.data[:-1]
        self.map_pub.publish(bad)
        rospy.sleep(0.5)
        response = self.plan()
        self.assertTrue(response.success, response.message)

    def test_3_the_requests_target_is_the_plans_target(self):
        # The explore action's target comes with every request: D_k is then each view's straight-line distance to
        # it; without one (this planner has no ~target) D_k is the path length from the robot.
        self.assertTrue(self.plan_when_ready().success)
        response = self.plan(has_target=True, target=Point(x=12.0, y=4.25))
        self.assertTrue(response.success, response.message)
        kept = [c for c in response.candidates.candidates if not c.rejected]
        self.assertTrue(kept)
        for c in kept:
            self.assertAlmostEqual(c.target_distance_m, math.hypot(c.pose.x - 12.0, c.pose.y - 4.25), places=6)
        kept = [c for c in self.plan().candidates.candidates if not c.rejected]
        self.assertTrue(kept)
        for c in kept:
            self.assertAlmostEqual(c.target_distance_m, c.path_length_m, places=6)
        response = self.plan(has_target=True, target=Point(x=float('nan'), y=0.0))
        self.assertFalse(response.success)
        self.assertIn('not finite', response.message)


if __name__ == '__main__':
    rostest.rosrun('trinocular_nbv', 'planner_check', PlannerCheck)
