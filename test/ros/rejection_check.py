#!/usr/bin/python3
"""A registration that cannot be trusted is refused with a reason and leaves the map unchanged:
~case kidnap (the robot is carried 1 m and turned 30 degrees, odometry does not see it) or
~case featureless (a view in a long corridor, which does not fix the position along it)."""
import math
import sys
import unittest

import rospy
import rostest
from geometry_msgs.msg import Pose2D
from nav_msgs.srv import GetMap

from cloud_util import wait_for
from route_util import Robot


class Rejection(unittest.TestCase):
    def map_now(self):
        rospy.wait_for_service('static_map', 10.0)
        return rospy.ServiceProxy('static_map', GetMap)().map

    def test_untrusted_registration_is_refused(self):
        case = rospy.get_param('~case')
        robot = Robot()
        self.assertTrue(robot.wait_ready(), 'the system did not come up')
        _, report, _ = robot.take_view()
        self.assertTrue(report.accepted and report.bootstrap, 'the first view should bootstrap the map')
        if case == 'kidnap':
            self.assertTrue(robot.drive_to(2.45, 4.25))
            _, report, _ = robot.take_view()
            self.assertTrue(report.accepted, report.reason)
            x, y, yaw = robot.true_pose
            teleport = rospy.Publisher('simulator/set_pose', Pose2D, queue_size=1, latch=True)
            teleport.publish(Pose2D(x=x + 1.0, y=y, theta=yaw + math.radians(30.0)))
            self.assertTrue(wait_for(lambda: abs(robot.true_pose[0] - (x + 1.0)) < 0.01, 10.0), 'set_pose ignored')
        else:
            self.assertTrue(robot.drive_to(1.0, 0.0))
        before = self.map_now()
        pose_before = robot.localized_pose()
        _, report, _ = robot.take_view()
        print('%s: accepted %s, reason "%s", goodness %.2f, matched %u, eigenvalues %s, correction %.3f m %.1f deg' %
              (case, report.accepted, report.reason, report.goodness, report.matched_points,
               ['%.4f' % e for e in report.information_eigenvalues], report.correction_m,
               math.degrees(report.correction_rad)))
        self.assertFalse(report.accepted, 'an untrusted registration was accepted')
        self.assertNotEqual(report.reason, '')
        if case == 'featureless':
            self.assertFalse(report.constrains_all_dof)
        rospy.sleep(2.0)
        after = self.map_now()
        self.assertEqual(after.info, before.info)
        self.assertEqual(after.data, before.data, 'the refused local map changed the map')
        pose_after = robot.localized_pose()
        self.assertAlmostEqual(pose_after[0], pose_before[0], delta=0.005, msg='odometry was not kept')
        self.assertAlmostEqual(pose_after[1], pose_before[1], delta=0.005, msg='odometry was not kept')


if __name__ == '__main__':
    rospy.init_node('rejection_check')
    rostest.rosrun('trinocular_nbv', 'rejection_check', Rejection, sys.argv)
