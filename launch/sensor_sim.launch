<!-- The simulated sensing chain in one nodelet manager: simulator, stripe triangulation and cloud
     filter, with robot_state_publisher for the head's tf. -->
<launch>
  <arg name="world" default="$(find trinocular_nbv)/worlds/office.yaml"/>
  <arg name="rviz" default="false"/>
  <!-- Simulated time driven by the simulator, real_time_factor simulated seconds per wall second (0: as fast as possible). -->
  <arg name="use_sim_time" default="true"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="seed" default="1"/>
  <arg name="manager" default="trinocular_manager"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <param name="robot_description" textfile="$(find trinocular_nbv)/urdf/trinocular_robot.urdf"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen">
    <param name="num_worker_threads" value="4"/>
  </node>

  <include file="$(find trinocular_nbv)/launch/simulator.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="world" value="$(arg world)"/>
    <arg name="publish_clock" value="$(arg use_sim_time)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/stripe_triangulation.launch">
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/cloud_filter.launch">
    <arg name="manager" value="$(arg manager)"/>
  </include>

  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find trinocular_nbv)/rviz/sensor.rviz"/>
</launch>
