#!/usr/bin/python3
"""A kidnapped robot is reported LOST and the exploration stops planning until an initial pose (see
kidnap_lost.test)."""
import math
import threading
import time
import unittest

import actionlib
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Pose2D, PoseWithCovarianceStamped
from move_base_msgs.msg import MoveBaseActionGoal
from std_msgs.msg import String
from std_srvs.srv import Trigger
from trinocular_nbv.msg import ExploreAction, ExploreGoal, RegistrationReport

from cloud_util import wait_for
from route_util import Robot

# Free corridor poses of worlds/office.yaml (the corridor runs along y 3.5-5.0, a pillar at x 7.0-7.4).
KIDNAP_SPOTS = [(5.5, 4.25), (9.0, 4.25), (1.0, 4.25), (12.0, 4.25)]
KIDNAP_M = 3.0
HELD_S = 8.0


class KidnapLost(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.reports, self.states, self.goals, self.statuses = [], [], [], []  # (wall s, message)
        rospy.Subscriber('registration_report', RegistrationReport, self._keep(self.reports), queue_size=20)
        rospy.Subscriber('exploration/state', String, self._keep(self.states), queue_size=20)
        rospy.Subscriber('move_base/goal', MoveBaseActionGoal, self._keep(self.goals), queue_size=20)
        rospy.Subscriber('/diagnostics', DiagnosticArray, self._on_diagnostics, queue_size=50)

    def _keep(self, into):
        def callback(msg):
            with self.lock:
                into.append((time.monotonic(), msg))
        return callback

    def _on_diagnostics(self, msg):
        with self.lock:
            for status in msg.status:
                if status.name.endswith(': localization'):
                    self.statuses.append((time.monotonic(), status))

    def since(self, what, t):
        with self.lock:
            return [m for w, m in what if w >= t]

    def test_kidnap_is_lost_and_planning_waits_for_an_initial_pose(self):
        robot = Robot()
        self.assertTrue(robot.wait_ready(), 'the system did not come up')
        client = actionlib.SimpleActionClient('explore', ExploreAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(90.0)), 'no explore action')
        client.send_goal(ExploreGoal(max_views=30))
        self.assertTrue(wait_for(lambda: sum(r.accepted for r in self.since(self.reports, 0)) >= 2, 300.0),
                        'the exploration did not register two views')

        # Held between steps, the robot is carried off.
        rospy.ServiceProxy('exploration/pause', Trigger)()
        self.assertTrue(wait_for(lambda: self.since(self.states, 0)[-1].data == 'paused', 240.0), 'not paused')
        x, y, yaw = robot.true_pose
        spot = next(s for s in KIDNAP_SPOTS if math.hypot(s[0] - x, s[1] - y) >= KIDNAP_M)
        teleport = rospy.Publisher('simulator/set_pose', Pose2D, queue_size=1, latch=True)
        teleport.publish(Pose2D(x=spot[0], y=spot[1], theta=yaw + math.pi / 2))
        self.assertTrue(wait_for(lambda: math.hypot(robot.true_pose[0] - spot[0], robot.true_pose[1] - spot[1]) < 0.01,
                                 10.0), 'set_pose ignored')
        kidnapped = time.monotonic()
        rospy.ServiceProxy('exploration/resume', Trigger)()

        self.assertTrue(wait_for(lambda: any(r.lost for r in self.since(self.reports, kidnapped)), 400.0),
                        'no report said lost: %s' % [(r.accepted, r.misfit, round(r.free_fraction_at_guess, 2),
                                                      r.reason) for r in self.since(self.reports, kidnapped)])
        after = self.since(self.reports, kidnapped)
        for r in after:
            print('after the kidnap: accepted %s, misfit %s (%.2f deep in free space), %u in a row, lost %s: %s' %
                  (r.accepted, r.misfit, r.free_fraction_at_guess, r.consecutive_misfits, r.lost, r.reason))
        self.assertFalse(any(r.accepted for r in after), 'a local map was registered from the wrong pose')
        with self.lock:
            first_misfit = next(w for w, r in self.reports if w >= kidnapped and r.misfit)
        self.assertTrue(wait_for(lambda: self.since(self.states, 0)[-1].data == 'paused: localization lost', 5.0),
                        'the exploration did not pause: %s' % self.since(self.states, 0)[-1].data)

        # Held: no goal for navigation, no view, the pause kept; the diagnostic ERROR naming LOST.
        held = time.monotonic()
        time.sleep(HELD_S)
        self.assertEqual(self.since(self.goals, held), [], 'a navigation goal was sent while lost')
        self.assertEqual(self.since(self.reports, held), [], 'a view was taken while lost')
        self.assertEqual(self.since(self.states, held), [], 'the exploration left the pause')
        self.assertTrue(any(s.level == DiagnosticStatus.ERROR and 'LOST' in s.message
                            for s in self.since(self.statuses, held)), 'no ERROR diagnostic naming LOST')
        levels = [s.level for s in self.since(self.statuses, first_misfit + 1.5)]
        self.assertTrue(levels and DiagnosticStatus.OK not in levels, 'localization OK while wrong')
        # The robot hardly moved: the pose the operator gives is where it stands.
        x, y, yaw = robot.true_pose
        initial = PoseWithCovarianceStamped()
        initial.header.frame_id = 'map'
        initial.header.stamp = rospy.Time(0)
        initial.pose.pose.position.x, initial.pose.pose.position.y = x, y
        initial.pose.pose.orientation.z, initial.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        initial.pose.covariance[0] = initial.pose.covariance[7] = 0.01
        initial.pose.covariance[35] = 0.005
        answered = time.monotonic()
        publisher = rospy.Publisher('initialpose', PoseWithCovarianceStamped, queue_size=1, latch=True)
        publisher.publish(initial)
        # The exploration goes on with a view from there (registered or not: the robot may have driven, lost, onto
        # ground the map has not seen), and the localization is no longer lost.
        self.assertTrue(wait_for(lambda: self.since(self.reports, answered), 300.0), 'no view after the initial pose')
        self.assertTrue(wait_for(lambda: any(s.level < DiagnosticStatus.ERROR
                                             for s in self.since(self.statuses, answered + 1.5)), 10.0),
                        'the localization stayed lost after the initial pose')
        report = self.since(self.reports, answered)[0]
        print('after the initial pose: accepted %s, lost %s: %s' % (report.accepted, report.lost, report.reason))
        self.assertFalse(report.lost)
        client.cancel_goal()
        self.assertTrue(client.wait_for_result(rospy.Duration(120.0)))


if __name__ == '__main__':
    rospy.init_node('kidnap_lost_check')
    rostest.rosrun('trinocular_nbv', 'kidnap_lost_check', KidnapLost)
