<!-- The simulator nodelet in an existing manager. -->
<launch>
  <arg name="manager"/>
  <arg name="world" default="$(find trinocular_nbv)/worlds/office.yaml"/>
  <arg name="config" default="$(find trinocular_nbv)/config/simulator.yaml"/>
  <arg name="publish_clock" default="false"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="seed" default="1"/>

  <node pkg="nodelet" type="nodelet" name="simulator" args="load trinocular_nbv/simulator $(arg manager)" output="screen">
    <rosparam file="$(arg config)" command="load"/>
    <param name="world_file" value="$(arg world)"/>
    <param name="publish_clock" value="$(arg publish_clock)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="seed" value="$(arg seed)"/>
  </node>
</launch>
