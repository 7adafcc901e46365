#!/usr/bin/python3
"""use_sim_time with no /clock yet: every nodelet but the simulator, the exploration executive among them, is up
while ROS time stands at 0.
1. for 8 s without a clock: the manager and its nodelets live, nothing is published on tf or on the outputs
   (no transform at time 0 that would poison a tf buffer), no error or fatal in the log;
2. the simulator loaded (its clock starts): map -> odom comes within 2 s of the first clock, a view is taken,
   registered and mapped, with stamps that are never 0."""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import OccupancyGrid
from nodelet.srv import NodeletLoad
from rosgraph_msgs.msg import Clock, Log
from sensor_msgs.msg import PointCloud2
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cloud_util import wait_for  # noqa: E402
from fault_util import manager_alive  # noqa: E402
from route_util import Robot  # noqa: E402
from trinocular_nbv.msg import LocalMap, RegistrationReport  # noqa: E402

NO_CLOCK_S = 8.0
OUTPUTS = [('trinocular/points', PointCloud2), ('trinocular/points_filtered', PointCloud2), ('local_map', LocalMap),
           ('registration_report', RegistrationReport), ('map', OccupancyGrid)]


class Recorder:
    """Stamps of tf and of the outputs, the first clock's wall time, errors in the log."""

    def __init__(self):
        self.lock = threading.Lock()
        self.outputs = {name: [] for name, _ in OUTPUTS}
        self.map_odom = []   # (wall time, stamp) of each map -> odom
        self.zero_tf = []    # child frames of transforms stamped 0
        self.tf_count = 0
        self.errors = []
        self.first_clock_wall = None
        for name, msg_type in OUTPUTS:
            rospy.Subscriber(name, msg_type, self._output, callback_args=name, queue_size=20)
        rospy.Subscriber('/tf', TFMessage, self._tf, queue_size=100)
        rospy.Subscriber('/rosout', Log, self._log, queue_size=200)
        rospy.Subscriber('/clock', Clock, self._clock, queue_size=1)

    def _output(self, msg, name):
        with self.lock:
            self.outputs[name].append(msg.header.stamp.to_sec())

    def _tf(self, msg):
        with self.lock:
            for t in msg.transforms:
                self.tf_count += 1
                if t.header.stamp.is_zero():
                    self.zero_tf.append(t.child_frame_id)
                if t.header.frame_id == 'map' and t.child_frame_id == 'odom':
                    self.map_odom.append((time.monotonic(), t.header.stamp.to_sec()))

    def _log(self, msg):
        if msg.level >= Log.ERROR:
            with self.lock:
                self.errors.append('%s: %s' % (msg.name, msg.msg))

    def _clock(self, msg):
        if self.first_clock_wall is None and not msg.clock.is_zero():
            self.first_clock_wall = time.monotonic()


class SimTimeNoClockCheck(unittest.TestCase):
    def test_the_pipeline_waits_for_the_clock_then_works(self):
        rospy.init_node('sim_time_no_clock_check')
        recorder = Recorder()
        # Six pipeline nodelets and the exploration executive.
        self.assertTrue(wait_for(lambda: manager_alive() is not None and len(manager_alive()) >= 7, 60.0),
                        'the nodelets did not come up: %s' % manager_alive())
        time.sleep(NO_CLOCK_S)
        nodelets = manager_alive()
        print('without a clock for %.0f s: nodelets %s' % (NO_CLOCK_S, nodelets))
        self.assertTrue(rospy.Time.now().is_zero(), 'ROS time moved without a clock')
        with recorder.lock:
            self.assertEqual(recorder.tf_count, 0, 'tf published without a clock')
            for name, stamps in recorder.outputs.items():
                self.assertEqual(stamps, [], '%s published without a clock' % name)
            self.assertEqual(recorder.errors, [], 'errors without a clock')

        load = rospy.ServiceProxy('/trinocular_manager/load_nodelet', NodeletLoad)
        self.assertTrue(load(name='/simulator', type='trinocular_nbv/simulator', remap_source_args=[],
                             remap_target_args=[], my_argv=[], bond_id='').success, 'the simulator did not load')
        self.assertTrue(wait_for(lambda: recorder.first_clock_wall is not None, 30.0), 'no clock')
        self.assertTrue(wait_for(lambda: recorder.map_odom, 10.0), 'no map -> odom after the clock started')
        with recorder.lock:
            first_tf_wall, _ = recorder.map_odom[0]
        tf_delay_s = first_tf_wall - recorder.first_clock_wall
        print('map -> odom %.2f s after the first clock' % tf_delay_s)
        self.assertLess(tf_delay_s, 2.0)

        robot = Robot()
        self.assertTrue(robot.wait_ready(), 'the robot did not come up after the clock')
        _, report, _ = robot.take_view()
        print('view at %.2f s: %s' % (report.header.stamp.to_sec(), 'registered' if report.accepted else report.reason))
        self.assertTrue(report.accepted, report.reason)
        self.assertTrue(wait_for(lambda: recorder.outputs['map'], 10.0), 'no map after the view')
        with recorder.lock:
            tf_stamps = [stamp for _, stamp in recorder.map_odom]
            self.assertEqual(recorder.zero_tf, [], 'transforms at time 0')
            for name, stamps in recorder.outputs.items():
                self.assertTrue(stamps, 'no %s after the clock' % name)
                self.assertNotIn(0.0, stamps, '%s stamped 0' % name)
            self.assertEqual(recorder.errors, [], 'errors after the clock')
        self.assertTrue(all(b > a for a, b in zip(tf_stamps, tf_stamps[1:])), 'map -> odom stamps not increasing')
        self.assertEqual(len(manager_alive()), len(nodelets) + 1, 'a nodelet is gone')


if __name__ == '__main__':
    rostest.rosrun('trinocular_nbv', 'sim_time_no_clock_check', SimTimeNoClockCheck)
