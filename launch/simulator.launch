<!-- The simulator nodelet in an existing manager: world, moving base with noisy odometry, head and sensor. -->
<launch>
  <arg name="manager"/>
  <arg name="world" default="$(find trinocular_nbv)/worlds/office.yaml"/>
  <arg name="config" default="$(find trinocular_nbv)/config/simulator.yaml"/>
  <arg name="publish_clock" default="false"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="seed" default="1"/>
  <!-- Seed of the odometry noise. -->
  <arg name="odom_seed" default="1"/>
  <!-- Publish the world's start on initialpose (false when an operator gives the initial pose). -->
  <arg name="publish_initial_pose" default="true"/>

  <node pkg="nodelet" type="nodelet" name="simulator" args="load trinocular_nbv/simulator $(arg manager)" output="screen">
    <rosparam file="$(arg config)" command="load"/>
    <param name="world_file" value="$(arg world)"/>
    <param name="publish_clock" value="$(arg publish_clock)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="odom_seed" value="$(arg odom_seed)"/>
    <param name="publish_initial_pose" value="$(arg publish_initial_pose)"/>
  </node>
</launch>
