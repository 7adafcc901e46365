#!/usr/bin/python3
"""Regenerates test/data/partial_office.{yaml,pgm}, the planner rostest's fixture: the office mapped from
two stops (the start and the corridor before the first doors). Run with mapping_sim.launch up:
  roslaunch trinocular_nbv mapping_sim.launch real_time_factor:=0 &
  test/ros/make_planner_fixture.py"""
import os
import sys

import rospy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from route_util import Robot  # noqa: E402
from trinocular_nbv.srv import SaveMap  # noqa: E402

rospy.init_node('make_planner_fixture')
robot = Robot()
assert robot.wait_ready(), 'the system did not come up'
for index, stop in enumerate([(1.0, 4.25), (2.2, 4.25)]):
    if index > 0:
        assert robot.drive_to(*stop), 'stop %s not reached' % (stop,)
    robot.take_view()
rospy.wait_for_service('/mapping/save_map')
basename = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'data', 'partial_office')
print(rospy.ServiceProxy('/mapping/save_map', SaveMap)(os.path.normpath(basename)))
