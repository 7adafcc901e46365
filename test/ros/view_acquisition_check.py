#!/usr/bin/python3
"""A default AcquireView sweep on the simulated sensing chain: the planned views, a well-formed LocalMap
whose points lie on the world's solids, the head back at its return pan; an invalid goal is refused."""
import math
import threading
import time
import unittest
import xml.etree.ElementTree as ElementTree

import actionlib
import numpy as np
import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState, PointField

from cloud_util import cloud_to_array, wait_for
from trinocular_nbv.msg import AcquireViewAction, AcquireViewGoal, LocalMap

NODE = '/view_acquisition'


def pan_plan_size(pan_min, pan_max, step):
    """Views of the nodelet's plan: both ends included, evenly spaced, at most step apart."""
    if pan_max == pan_min:
        return 1
    return int(math.ceil((pan_max - pan_min) / step - 1e-9)) + 1


def joint_limits(urdf_xml, name):
    limit = ElementTree.fromstring(urdf_xml).find("joint[@name='%s']/limit" % name)
    return float(limit.get('lower')), float(limit.get('upper'))


def solid_prisms(world):
    """Footprints (N, 2) and heights of the world's solids: one box per wall segment, extended by half the
    thickness at both ends, and the obstacles (as World::solids())."""
    default_height = world.get('wall_height', 2.0)
    prisms = []
    for wall in world.get('walls', []):
        half = 0.5 * wall.get('thickness', 0.1)
        pts = np.asarray(wall['points'], float)
        for a, b in zip(pts[:-1], pts[1:]):
            d = (b - a) / np.linalg.norm(b - a)
            n = np.array([-d[1], d[0]])
            a, b = a - half * d, b + half * d
            prisms.append((np.array([a + half * n, b + half * n, b - half * n, a - half * n]),
                           wall.get('height', default_height)))
    for obstacle in world.get('obstacles', []):
        prisms.append((np.asarray(obstacle['points'], float), obstacle.get('height', default_height)))
    return prisms


def distance_to_prism(points, footprint, height):
    """Distance of each point (N, 3) to the surface of a prism standing on the floor (floor face left out)."""
    xy = points[:, :2]
    edge_distance = np.full(len(points), np.inf)
    inside = np.zeros(len(points), bool)
    for a, b in zip(footprint, np.roll(footprint, -1, axis=0)):
        ab = b - a
        t = np.clip(((xy - a) @ ab) / (ab @ ab), 0.0, 1.0)
        edge_distance = np.minimum(edge_distance, np.linalg.norm(xy - (a + t[:, None] * ab), axis=1))
        # Even-odd rule: count crossings of a ray towards +x.
        crosses = (a[1] > xy[:, 1]) != (b[1] > xy[:, 1])
        x_cross = a[0] + (xy[:, 1] - a[1]) * ab[0] / np.where(ab[1] == 0, 1.0, ab[1])
        inside ^= crosses & (xy[:, 0] < x_cross)
    z = points[:, 2]
    above = np.maximum(z - height, 0.0)
    outside_distance = np.hypot(edge_distance, above)
    inside_distance = np.where(z > height, z - height, np.minimum(edge_distance, height - z))
    return np.where(inside, inside_distance, outside_distance)


def to_world(points_local, pose):
    """Points of the local frame moved by a planar pose (x, y, yaw)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.empty_like(points_local)
    out[:, 0] = x + c * points_local[:, 0] - s * points_local[:, 1]
    out[:, 1] = y + s * points_local[:, 0] + c * points_local[:, 1]
    out[:, 2] = points_local[:, 2]
    return out


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class ViewAcquisitionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.local_maps = []
        cls.true_pose = None
        cls.joints = None
        with open(rospy.get_param('~world_file')) as f:
            cls.world = yaml.safe_load(f)
        rospy.Subscriber('/local_map', LocalMap, cls.on_local_map, queue_size=5)
        rospy.Subscriber('/sim/true_pose', PoseStamped, cls.on_true_pose, queue_size=5)
        rospy.Subscriber('/joint_states', JointState, cls.on_joints, queue_size=5)
        cls.client = actionlib.SimpleActionClient('/acquire_view', AcquireViewAction)
        assert wait_for(lambda: cls.client.wait_for_server(rospy.Duration(0.1)), 60.0), 'no acquire_view server'
        assert wait_for(lambda: cls.true_pose is not None and cls.joints is not None, 30.0), 'no simulator'

    @classmethod
    def on_local_map(cls, msg):
        with cls.lock:
            cls.local_maps.append(msg)

    @classmethod
    def on_true_pose(cls, msg):
        cls.true_pose = msg

    @classmethod
    def on_joints(cls, msg):
        cls.joints = dict(zip(msg.name, msg.position))

    def run_goal(self, goal, timeout_s):
        feedback = []
        self.client.send_goal(goal, feedback_cb=feedback.append)
        finished = wait_for(lambda: self.client.wait_for_result(rospy.Duration(0.1)), timeout_s)
        self.assertTrue(finished, 'no result within %.0f s' % timeout_s)
        return self.client.get_state(), self.client.get_result(), feedback

    def test_01_default_sweep(self):
        pan_min, pan_max = joint_limits(rospy.get_param('/robot_description'), 'pan_joint')
        pan_min = rospy.get_param(NODE + '/pan_min_rad', pan_min)
        pan_max = rospy.get_param(NODE + '/pan_max_rad', pan_max)
        views = pan_plan_size(pan_min, pan_max, rospy.get_param(NODE + '/pan_step_rad'))
        pose_before = self.true_pose.pose

        start = time.monotonic()
        state, result, feedback = self.run_goal(AcquireViewGoal(), 70.0)
        wall_s = time.monotonic() - start
        self.assertEqual(state, GoalStatus.SUCCEEDED, 'sweep not succeeded: %s' % (result and result.message))
        self.assertEqual(result.views, views)
        self.assertEqual([f.view for f in feedback], list(range(1, views + 1)))
        self.assertGreater(result.points, rospy.get_param('~min_points'))

        self.assertTrue(wait_for(lambda: any(m.header.stamp == result.stamp for m in self.local_maps), 5.0),
                        'no LocalMap with the result stamp')
        with self.lock:
            local_map = [m for m in self.local_maps if m.header.stamp == result.stamp][0]

        # Well-formed (as validateLocalMap): frames, sizes, offsets, origins, pose.
        self.assertEqual(local_map.header.frame_id, 'odom')
        self.assertEqual(local_map.cloud.header.frame_id, 'base_link')
        self.assertEqual(local_map.cloud.header.stamp, local_map.header.stamp)
        cloud = local_map.cloud
        self.assertEqual(cloud.width * cloud.height, result.points)
        self.assertEqual(len(cloud.data), cloud.row_step * cloud.height)
        fields = {f.name: f for f in cloud.fields}
        for name in 'xyz':
            self.assertEqual(fields[name].datatype, PointField.FLOAT32)
        offsets = list(local_map.view_offsets)
        self.assertEqual(len(offsets), views)
        self.assertEqual(len(local_map.view_origins), views)
        self.assertEqual(offsets[0], 0)
        self.assertTrue(all(a <= b for a, b in zip(offsets, offsets[1:])), offsets)
        self.assertLessEqual(offsets[-1], result.points)
        for origin in local_map.view_origins:
            # The left camera: about 0.9 m up and within 0.2 m of the pan axis.
            self.assertTrue(0.8 < origin.z < 1.1 and math.hypot(origin.x, origin.y) < 0.2, origin)
        # The camera turns about the pan axis (base z) with the head: its bearing follows the pan angles.
        bearings = np.unwrap([math.atan2(o.y, o.x) for o in local_map.view_origins])
        pans = np.array([f.pan_rad for f in feedback])
        np.testing.assert_allclose(bearings - bearings[0], pans - pans[0], atol=0.02)
        q = local_map.pose.orientation
        self.assertAlmostEqual(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0, places=6)

        # At the start, odom is the world's start pose; the robot did not move.
        true_pose = self.true_pose.pose
        self.assertAlmostEqual(true_pose.position.x, pose_before.position.x, places=6)
        self.assertAlmostEqual(true_pose.position.y, pose_before.position.y, places=6)
        start_x, start_y, start_yaw = self.world['start']
        self.assertAlmostEqual(true_pose.position.x, start_x, places=6)
        self.assertAlmostEqual(local_map.pose.position.x, 0.0, places=6)
        self.assertAlmostEqual(local_map.pose.position.y, 0.0, places=6)
        self.assertAlmostEqual(yaw_of(local_map.pose.orientation), 0.0, places=6)

        array = cloud_to_array(cloud)
        points = np.column_stack([array['x'], array['y'], array['z']]).astype(np.float64)
        self.assertTrue(np.all(np.isfinite(points)))
        world_points = to_world(points, (true_pose.position.x, true_pose.position.y, yaw_of(true_pose.orientation)))
        view_of_point = np.repeat(np.arange(views), np.diff(offsets + [result.points]))
        origins = np.array([[o.x, o.y, o.z] for o in local_map.view_origins])
        range_m = np.linalg.norm(points - origins[view_of_point], axis=1)
        keep = world_points[:, 2] > rospy.get_param('~min_height_m')
        world_points, range_m = world_points[keep], range_m[keep]
        distance = np.full(len(world_points), np.inf)
        for footprint, height in solid_prisms(self.world):
            distance = np.minimum(distance, distance_to_prism(world_points, footprint, height))
        # The sensor's range noise grows with the square of the range (17 mm at 3 m in simple_room): the tight
        # tolerance holds for the nearer points, where the transforms alone decide; a looser one for all.
        near = range_m <= rospy.get_param('~near_range_m')
        tolerance, far_tolerance = rospy.get_param('~surface_tolerance_m'), rospy.get_param('~far_tolerance_m')
        near_on_surface = float(np.mean(distance[near] <= tolerance))
        all_on_surface = float(np.mean(distance <= far_tolerance))
        per_view = np.diff(offsets + [result.points]).tolist()
        summary = ('sweep of %d views in %.1f s wall: %d points (per view %s); within %.0f mm of a solid: %.2f %% of '
                   'the %d points within %.1f m range; within %.0f mm: %.2f %% of all; median %.1f mm, '
                   '99th percentile %.1f mm'
                   % (views, wall_s, result.points, per_view, 1e3 * tolerance, 100.0 * near_on_surface,
                      np.count_nonzero(near), rospy.get_param('~near_range_m'), 1e3 * far_tolerance,
                      100.0 * all_on_surface, 1e3 * np.median(distance), 1e3 * np.percentile(distance, 99)))
        rospy.loginfo(summary)
        print(summary)
        self.assertGreater(np.count_nonzero(near), 0.5 * len(distance), summary)
        self.assertGreaterEqual(near_on_surface, rospy.get_param('~min_on_surface_fraction'), summary)
        self.assertGreaterEqual(all_on_surface, rospy.get_param('~min_on_surface_fraction'), summary)

        # The head went back to the return pan once the map was out.
        return_pan = rospy.get_param(NODE + '/return_pan_rad')
        self.assertTrue(wait_for(lambda: abs(self.joints['pan_joint'] - return_pan) < 0.01, 10.0),
                        'head at pan %.3f, not %.3f' % (self.joints['pan_joint'], return_pan))
        self.assertNotIn('head not back', result.message)

    def test_02_min_above_max_aborts(self):
        goal = AcquireViewGoal(pan_min_rad=0.5, pan_max_rad=-0.5, pan_step_rad=0.3, tilt_rad=0.35)
        state, result, _ = self.run_goal(goal, 10.0)
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn('invalid goal', result.message)
        self.assertIn('pan_min_rad', result.message)
        self.assertEqual(result.views, 0)


if __name__ == '__main__':
    rospy.init_node('view_acquisition_check')
    rostest.rosrun('trinocular_nbv', 'view_acquisition_check', ViewAcquisitionTest)
