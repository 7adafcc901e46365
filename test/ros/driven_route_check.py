#!/usr/bin/python3
"""A driven route through the office: at every stop the robot scans, registers and maps. The registered
pose stays within 3 cm and 1 degree of the truth while odometry alone drifts at least 10 times farther;
the final map has under 0.5 % false free cells."""
import math
import os
import sys
import unittest

import rospy
import rostest
from nav_msgs.srv import GetMap

from route_util import Robot, compose, pose_error, yaw_of

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts'))
from world_util import false_free, load_world  # noqa: E402

# Stops (x, y) in the office: along the corridor, through a door into the lower-left room and back,
# through the upper door into the upper-left room. The first is the start. A stop in each doorway sees
# both sides, so every local map overlaps the map made so far. Along the corridor, whose walls leave its
# axis free, every stop has a structure across the axis within the sensor's 3 m (a jamb facing it, the
# pillar), as a view planner keeping localization well-conditioned would choose.
STOPS = [(1.0, 4.25), (2.45, 4.25), (2.45, 3.5), (2.45, 2.4), (2.45, 1.25), (3.5, 0.8), (2.45, 2.4),
         (2.45, 4.25), (3.35, 4.25), (4.2, 4.25), (4.95, 4.25), (4.95, 5.0), (4.95, 6.0), (4.0, 6.6),
         (5.8, 6.8)]


class DrivenRoute(unittest.TestCase):
    def test_route(self):
        world = load_world(rospy.get_param('~world'))
        start = tuple(world['start'])
        stops = [tuple(stop) for stop in rospy.get_param('~stops', STOPS)]
        robot = Robot()
        self.assertTrue(robot.wait_ready(), 'the system did not come up')
        errors = []
        for index, stop in enumerate(stops):
            if index > 0:
                self.assertTrue(robot.drive_to(*stop), 'stop %d %s not reached' % (index, stop))
            result, report, local_map = robot.take_view()
            self.assertTrue(report.accepted, 'stop %d: registration rejected: %s' % (index, report.reason))
            p = report.pose.pose
            registered = (p.position.x, p.position.y, yaw_of(p.orientation))
            odometry_only = compose(start, (local_map.pose.position.x, local_map.pose.position.y,
                                            yaw_of(local_map.pose.orientation)))
            error = pose_error(registered, robot.true_pose)
            odometry_error = pose_error(odometry_only, robot.true_pose)
            errors.append((error, odometry_error))
            print('stop %2d at (%.2f, %.2f): %u views, %6u points | registered error %5.1f mm %5.2f deg '
                  '(%+.3f, %+.3f) | '
                  'odometry only %6.1f mm %5.2f deg | goodness %.2f, matched %u, min eigenvalue %.3f%s' %
                  (index, stop[0], stop[1], result.views, result.points, 1e3 * error[0], math.degrees(error[1]),
                   registered[0] - robot.true_pose[0], registered[1] - robot.true_pose[1],
                   1e3 * odometry_error[0], math.degrees(odometry_error[1]), report.goodness, report.matched_points,
                   report.information_eigenvalues[0], ' (bootstrap)' if report.bootstrap else ''))
            sys.stdout.flush()
            self.assertLessEqual(error[0], 0.03, 'stop %d: position error %.3f m' % (index, error[0]))
            self.assertLessEqual(error[1], math.radians(1.0), 'stop %d: heading error %.2f deg' %
                                 (index, math.degrees(error[1])))

        (final, final_odometry) = errors[-1]
        print('end: registered %.1f mm %.2f deg, odometry only %.1f mm %.2f deg (ratio %.0f)' %
              (1e3 * final[0], math.degrees(final[1]), 1e3 * final_odometry[0], math.degrees(final_odometry[1]),
               final_odometry[0] / max(final[0], 1e-6)))
        self.assertGreaterEqual(final_odometry[0], 10.0 * final[0], 'odometry alone is not 10 times worse')

        rospy.wait_for_service('static_map', 10.0)
        grid = rospy.ServiceProxy('static_map', GetMap)().map
        wrong, free = false_free(world, grid)
        print('map: %u x %u cells, %u free, %u false free (%.3f %%)' %
              (grid.info.width, grid.info.height, free, wrong, 100.0 * wrong / max(free, 1)))
        self.assertGreater(free, 10000)
        self.assertLess(wrong, 0.005 * free)


if __name__ == '__main__':
    rospy.init_node('driven_route_check')
    rostest.rosrun('trinocular_nbv', 'driven_route_check', DrivenRoute, sys.argv)
