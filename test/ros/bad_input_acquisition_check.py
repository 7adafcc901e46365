#!/usr/bin/python3
"""Faults of the view acquisition against a scripted robot: this process drives /clock and plays an ideal
head (joint_states following the commands), the base's tf and a cloud source, and breaks each in turn."""
import math
import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TransformStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, PointCloud2, PointField
from std_msgs.msg import Float64

from cloud_util import cloud_to_array, wait_for
from fault_util import manager_alive
from nodelet.srv import NodeletLoad, NodeletUnload
from trinocular_nbv.msg import AcquireViewAction, AcquireViewGoal, LocalMap

TICK_NS = 10 * 1000 * 1000
SENSOR_IN_BASE = (0.1, 0.06, 0.9)
# Three views at -0.3, 0 and 0.3 rad; seven for the tests that break in after the first view.
SHORT_GOAL = dict(pan_min_rad=-0.3, pan_max_rad=0.3, pan_step_rad=0.3, tilt_rad=0.35)
LONG_GOAL = dict(pan_min_rad=-0.9, pan_max_rad=0.9, pan_step_rad=0.3, tilt_rad=0.35)


def wall_points():
    """100 points of a wall 1.5 m ahead of the base."""
    y, z = np.meshgrid(np.linspace(-0.5, 0.5, 10), np.linspace(0.3, 1.5, 10))
    return np.column_stack([np.full(y.size, 1.5), y.ravel(), z.ravel()]).astype('<f4')


def make_cloud(points, stamp, frame='base_link'):
    msg = PointCloud2()
    msg.header.stamp, msg.header.frame_id = stamp, frame
    msg.height, msg.width = 1, len(points)
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, n in enumerate('xyz')]
    msg.point_step, msg.row_step = 12, 12 * len(points)
    msg.is_dense = True
    msg.data = np.asarray(points, dtype='<f4').tobytes()
    return msg


class ScriptedRobot:
    """Simulated time in ticks of 10 ms at real-time rate; joint_states and tf every 50 ms, a cloud every 200 ms."""

    def __init__(self):
        self.lock = threading.Lock()
        self.sim_ns = 10 ** 9
        self.pan, self.tilt = 0.0, 0.0
        self.head_mode = 'follow'    # follow | silent | stuck (0.1 rad short of the pan command)
        self.cloud_mode = 'wall'     # wall | empty | silent | alternate_bad (every other cloud truncated)
        self.base_speed_m_s = 0.0
        self.base_x, self.base_y, self.base_yaw = 0.0, 0.0, 0.0
        self.clouds_sent = 0
        self.latest_before_jump_ns = 0
        self.clock_pub = rospy.Publisher('/clock', Clock, queue_size=10)
        self.joint_pub = rospy.Publisher('/joint_states', JointState, queue_size=10)
        self.cloud_pub = rospy.Publisher('/trinocular/points_filtered', PointCloud2, queue_size=5)
        self.tf = tf2_ros.TransformBroadcaster()
        rospy.Subscriber('/head/pan/command', Float64, self.on_pan, queue_size=5)
        rospy.Subscriber('/head/tilt/command', Float64, self.on_tilt, queue_size=5)
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def on_pan(self, msg):
        with self.lock:
            self.pan = msg.data

    def on_tilt(self, msg):
        with self.lock:
            self.tilt = msg.data

    def set(self, **modes):
        with self.lock:
            for key, value in modes.items():
                setattr(self, key, value)

    def jump_back(self, seconds):
        with self.lock:
            self.latest_before_jump_ns = self.sim_ns
            self.sim_ns -= int(seconds * 1e9)

    def past_the_jump(self):
        with self.lock:
            return self.sim_ns > self.latest_before_jump_ns

    def transform(self, stamp, parent, child, xyz, yaw=0.0):
        t = TransformStamped()
        t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = xyz
        t.transform.rotation.z, t.transform.rotation.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
        return t

    def run(self):
        tick = 0
        next_wall = time.monotonic()
        while not rospy.is_shutdown():
            with self.lock:
                self.sim_ns += TICK_NS
                self.base_x += self.base_speed_m_s * TICK_NS * 1e-9
                stamp = rospy.Time(0, self.sim_ns)
                pan, tilt, head_mode, cloud_mode = self.pan, self.tilt, self.head_mode, self.cloud_mode
                base = (self.base_x, self.base_y, 0.0), self.base_yaw
            self.clock_pub.publish(Clock(clock=stamp))
            if tick % 5 == 0:
                self.tf.sendTransform([self.transform(stamp, 'odom', 'base_link', *base),
                                       self.transform(stamp, 'base_link', 'left_camera_optical_frame',
                                                      SENSOR_IN_BASE)])
                if head_mode != 'silent':
                    joints = JointState(name=['pan_joint', 'tilt_joint'], velocity=[0.0, 0.0])
                    joints.header.stamp = stamp
                    joints.position = [pan + (0.1 if head_mode == 'stuck' else 0.0), tilt]
                    self.joint_pub.publish(joints)
            if tick % 20 == 0 and cloud_mode != 'silent':
                cloud = make_cloud(wall_points() if cloud_mode != 'empty' else np.zeros((0, 3)), stamp)
                if cloud_mode == 'alternate_bad' and self.clouds_sent % 2 == 1:
                    cloud.data = cloud.data[:-7]
                self.cloud_pub.publish(cloud)
                self.clouds_sent += 1
            tick += 1
            next_wall += TICK_NS * 1e-9
            time.sleep(max(0.0, next_wall - time.monotonic()))


class Diagnostics:
    def __init__(self):
        self.lock = threading.Lock()
        self.statuses = []
        rospy.Subscriber('/diagnostics', DiagnosticArray, self.on_diagnostics, queue_size=20)

    def on_diagnostics(self, msg):
        with self.lock:
            self.statuses.extend(msg.status)

    def clear(self):
        with self.lock:
            self.statuses = []

    def naming(self, status_name, words, timeout_s):
        def find():
            with self.lock:
                return next((s for s in self.statuses if s.name == status_name and s.level >= DiagnosticStatus.WARN
                             and words in s.message), None)
        return wait_for(find, timeout_s)


class BadInputAcquisitionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.robot = ScriptedRobot()
        cls.diagnostics = Diagnostics()
        cls.lock = threading.Lock()
        cls.local_maps = []
        rospy.Subscriber('/local_map', LocalMap, cls.on_local_map, queue_size=5)
        cls.client = actionlib.SimpleActionClient('/acquire_view', AcquireViewAction)
        cls.no_tf_client = actionlib.SimpleActionClient('/no_tf/acquire_view', AcquireViewAction)
        for client in (cls.client, cls.no_tf_client):
            assert wait_for(lambda: client.wait_for_server(rospy.Duration(0.1)), 60.0), 'no acquire_view server'

    @classmethod
    def on_local_map(cls, msg):
        with cls.lock:
            cls.local_maps.append(msg)

    def setUp(self):
        self.robot.set(head_mode='follow', cloud_mode='wall', base_speed_m_s=0.0, base_x=0.0, base_y=0.0, base_yaw=0.0)
        self.diagnostics.clear()

    def tearDown(self):
        self.assertIsNotNone(manager_alive(), 'the manager died')

    def run_goal(self, goal, on_first_feedback=None, client=None, timeout_s=20.0):
        client = client or self.client
        feedback = []

        def on_feedback(msg):
            feedback.append(msg)
            if len(feedback) == 1 and on_first_feedback:
                on_first_feedback()
        client.send_goal(AcquireViewGoal(**goal), feedback_cb=on_feedback)
        self.assertTrue(wait_for(lambda: client.wait_for_result(rospy.Duration(0.05)), timeout_s),
                        'no result within %.0f s' % timeout_s)
        return client.get_state(), client.get_result(), feedback

    def assert_aborted(self, goal, words, client=None):
        state, result, _ = self.run_goal(goal, client=client)
        self.assertEqual(state, GoalStatus.ABORTED, 'not aborted: %s' % result.message)
        self.assertIn(words, result.message)
        rospy.loginfo('aborted as expected: %s', result.message)
        return result

    def local_map_at(self, stamp):
        self.assertTrue(wait_for(lambda: any(m.header.stamp == stamp for m in self.local_maps), 5.0),
                        'no LocalMap with the result stamp')
        with self.lock:
            return [m for m in self.local_maps if m.header.stamp == stamp][0]

    def test_00_sweep_assembles_the_clouds(self):
        self.assertTrue(wait_for(lambda: self.robot.cloud_pub.get_num_connections() == 0, 5.0),
                        'subscribed to clouds outside a sweep')
        self.robot.set(base_x=1.0, base_y=0.5, base_yaw=0.3)
        connections = []
        state, result, feedback = self.run_goal(
            SHORT_GOAL, on_first_feedback=lambda: connections.append(self.robot.cloud_pub.get_num_connections()))
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        self.assertEqual((result.views, result.points), (3, 300))
        self.assertEqual([round(f.pan_rad, 6) for f in feedback], [-0.3, 0.0, 0.3])
        self.assertEqual(connections, [1])
        self.assertTrue(wait_for(lambda: self.robot.cloud_pub.get_num_connections() == 0, 5.0),
                        'still subscribed to clouds after the sweep')
        local_map = self.local_map_at(result.stamp)
        self.assertEqual(list(local_map.view_offsets), [0, 100, 200])
        for origin in local_map.view_origins:
            self.assertAlmostEqual(origin.x, SENSOR_IN_BASE[0], places=5)
            self.assertAlmostEqual(origin.y, SENSOR_IN_BASE[1], places=5)
            self.assertAlmostEqual(origin.z, SENSOR_IN_BASE[2], places=5)
        # The local map's pose is the base's in odom; the local frame is the base frame, so points given in the
        # base frame come out unchanged.
        pose = local_map.pose
        self.assertEqual(local_map.header.frame_id, 'odom')
        self.assertEqual(local_map.cloud.header.frame_id, 'base_link')
        self.assertAlmostEqual(pose.position.x, 1.0, places=6)
        self.assertAlmostEqual(pose.position.y, 0.5, places=6)
        self.assertAlmostEqual(2.0 * math.atan2(pose.orientation.z, pose.orientation.w), 0.3, places=6)
        array = cloud_to_array(local_map.cloud)
        np.testing.assert_allclose(np.column_stack([array['x'], array['y'], array['z']])[:100], wall_points(),
                                   atol=1e-6)

    def test_01_invalid_goals_are_refused(self):
        nan = float('nan')
        for change, words in [(dict(pan_min_rad=0.5, pan_max_rad=-0.5), 'pan_min_rad 0.500 > pan_max_rad'),
                              (dict(pan_min_rad=nan), 'finite'),
                              (dict(tilt_rad=float('inf')), 'finite'),
                              (dict(pan_max_rad=3.0), 'outside the joint limits'),
                              (dict(tilt_rad=1.0), 'tilt 1.000 rad outside the joint limits'),
                              (dict(pan_step_rad=-0.1), 'must be positive')]:
            goal = dict(SHORT_GOAL, **change)
            result = self.assert_aborted(goal, 'invalid goal')
            self.assertIn(words, result.message)
            self.assertEqual(result.views, 0)

    def test_02_bad_clouds_are_dropped(self):
        self.robot.set(cloud_mode='alternate_bad')
        state, result, _ = self.run_goal(SHORT_GOAL)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        self.assertEqual(result.points, 300)
        self.assertIsNotNone(self.diagnostics.naming('view_acquisition: view acquisition', 'bad cloud', 5.0),
                             'no diagnostic naming the bad cloud')

    def test_03_empty_views_are_kept(self):
        self.robot.set(cloud_mode='empty')
        state, result, _ = self.run_goal(SHORT_GOAL)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        self.assertEqual((result.views, result.points), (3, 0))
        self.assertIn('empty', result.message)
        local_map = self.local_map_at(result.stamp)
        self.assertEqual(list(local_map.view_offsets), [0, 0, 0])
        self.assertEqual(len(local_map.view_origins), 3)
        self.assertEqual(local_map.cloud.width * local_map.cloud.height, 0)

    def test_04_missing_tf_aborts(self):
        result = self.assert_aborted(SHORT_GOAL, 'missing tf', client=self.no_tf_client)
        self.assertIn('frame_without_tf', result.message)
        self.assertIsNotNone(self.diagnostics.naming('no_tf/view_acquisition: view acquisition', 'missing tf', 5.0),
                             'no diagnostic naming the missing tf')

    def test_05_no_cloud_aborts(self):
        self.robot.set(cloud_mode='silent')
        self.assert_aborted(SHORT_GOAL, 'no cloud')

    def test_06_no_joint_states_aborts(self):
        self.robot.set(head_mode='silent')
        self.assert_aborted(SHORT_GOAL, 'no joint_states')

    def test_07_head_that_does_not_settle_aborts(self):
        self.robot.set(head_mode='stuck')
        self.assert_aborted(SHORT_GOAL, 'head did not settle at pan -0.300')

    def test_08_robot_moving_aborts(self):
        self.robot.set(base_speed_m_s=0.2)
        self.assert_aborted(SHORT_GOAL, 'robot moved')

    def test_09_preempt_stops_the_sweep(self):
        state, result, feedback = self.run_goal(LONG_GOAL, on_first_feedback=self.client.cancel_goal)
        self.assertEqual(state, GoalStatus.PREEMPTED, result.message)
        self.assertLess(len(feedback), 7)

    def test_10_time_going_backwards_aborts(self):
        state, result, _ = self.run_goal(LONG_GOAL, on_first_feedback=lambda: self.robot.jump_back(1.0))
        self.assertEqual(state, GoalStatus.ABORTED, result.message)
        self.assertIn('time went backwards', result.message)

    def test_11_sweep_after_the_faults(self):
        # actionlib's SimpleActionServer recalls goals stamped before its last one: wait for the clock to
        # pass the time before the jump.
        self.assertTrue(wait_for(self.robot.past_the_jump, 5.0))
        state, result, _ = self.run_goal(SHORT_GOAL)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        self.assertEqual((result.views, result.points), (3, 300))

    def load_instance(self, ns, params):
        """Loads another acquisition into the manager, in namespace ns, sharing the head, clouds and tf."""
        rospy.set_param(ns + '/robot_description', rospy.get_param('/robot_description'))
        for key, value in params.items():
            rospy.set_param(ns + '/view_acquisition/' + key, value)
        shared = ['joint_states', 'head/pan/command', 'head/tilt/command', 'trinocular/points_filtered']
        load = rospy.ServiceProxy('/trinocular_manager/load_nodelet', NodeletLoad)
        self.assertTrue(load(name=ns + '/view_acquisition', type='trinocular_nbv/view_acquisition',
                             remap_source_args=[ns + '/' + t for t in shared],
                             remap_target_args=['/' + t for t in shared], my_argv=[], bond_id='').success)
        client = actionlib.SimpleActionClient(ns + '/acquire_view', AcquireViewAction)
        self.assertTrue(wait_for(lambda: client.wait_for_server(rospy.Duration(0.1)), 30.0))
        return client

    def unload_instance(self, ns):
        unload = rospy.ServiceProxy('/trinocular_manager/unload_nodelet', NodeletUnload)
        self.assertTrue(unload(name=ns + '/view_acquisition').success)

    def test_12_several_clouds_per_view_form_one_view(self):
        client = self.load_instance('/two_clouds', {'clouds_per_view': 2})
        state, result, feedback = self.run_goal(SHORT_GOAL, client=client)
        self.unload_instance('/two_clouds')
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        self.assertEqual((result.views, result.points), (3, 600))
        self.assertEqual([f.points for f in feedback], [200, 200, 200])

    def test_13_unloading_during_a_sweep_ends_it(self):
        client = self.load_instance('/unload_check', {'view_timeout_s': 60.0})
        self.robot.set(cloud_mode='silent')
        client.send_goal(AcquireViewGoal(**SHORT_GOAL))
        self.assertTrue(wait_for(lambda: self.robot.cloud_pub.get_num_connections() > 0, 10.0),
                        'the sweep did not start')
        start = time.monotonic()
        self.unload_instance('/unload_check')
        self.assertLess(time.monotonic() - start, 5.0, 'unloading waited for the sweep')

if __name__ == '__main__':
    rospy.init_node('bad_input_acquisition_check')
    rostest.rosrun('trinocular_nbv', 'bad_input_acquisition', BadInputAcquisitionTest)
