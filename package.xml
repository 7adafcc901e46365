<?xml version="1.0"?>
<package format="3">
  <name>trinocular_nbv</name>
  <version>0.1.0</version>
  <description>
    Next-best-view exploration for a mobile robot with an active trinocular sensor (two cameras
    and a multi-stripe laser projector): stripe triangulation, PCL filtering, mapping, ICP
    localization and fuzzy generate-and-test view planning, with a simulator. After Kim and Cho,
    "An Active View Planning Method for Mobile Robots Using A Trinocular Visual Sensor".
  </description>
  <maintainer email="maintainers@trinocular-nbv.example">trinocular_nbv maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>message_filters</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>urdf</depend>
  <depend>nav_msgs</depend>
  <depend>map_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <depend>std_srvs</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>move_base_msgs</depend>
  <depend>eigen</depend>
  <depend>libpcl-all-dev</depend>
  <depend>libopencv-dev</depend>
  <depend>yaml-cpp</depend>
  <depend>mrpt2</depend>
  <depend>octomap</depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>roslaunch</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
    <!-- Test-only probes, built with the tests. -->
    <nodelet plugin="${prefix}/test/test_nodelet_plugins.xml"/>
  </export>
</package>
