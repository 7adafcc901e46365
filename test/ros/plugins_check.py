#!/usr/bin/python3
"""Loads every class of nodelet_plugins.xml into a manager: a stale or unbuilt entry fails."""
import os
import unittest
import xml.etree.ElementTree as ET

import rospkg
import rospy
import rostest
from nodelet.srv import NodeletLoad, NodeletUnload


class PluginsTest(unittest.TestCase):
    def test_every_declared_plugin_loads(self):
        path = os.path.join(rospkg.RosPack().get_path('trinocular_nbv'), 'nodelet_plugins.xml')
        classes = [c.get('name') for c in ET.parse(path).getroot().iter('class')]
        self.assertGreaterEqual(len(classes), 3)
        rospy.wait_for_service('/plugin_manager/load_nodelet', timeout=30.0)
        load = rospy.ServiceProxy('/plugin_manager/load_nodelet', NodeletLoad)
        unload = rospy.ServiceProxy('/plugin_manager/unload_nodelet', NodeletUnload)
        for i, name in enumerate(classes):
            instance = '/plugin_check_%d' % i
            self.assertTrue(load(name=instance, type=name, remap_source_args=[], remap_target_args=[], my_argv=[],
                                 bond_id='').success, 'plugin %s did not load' % name)
            self.assertTrue(unload(name=instance).success, 'plugin %s did not unload' % name)


if __name__ == '__main__':
    rospy.init_node('plugins_check')
    rostest.rosrun('trinocular_nbv', 'plugins', PluginsTest)
