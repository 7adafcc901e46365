<!-- The localization nodelet in an existing manager: local_map, map and initialpose in; map -> odom tf,
     registration_report and localized_pose out. -->
<launch>
  <arg name="manager"/>
  <arg name="config" default="$(find trinocular_nbv)/config/localization.yaml"/>
  <!-- Pose of base_link in map [x_m, y_m, yaw_rad] until an initialpose arrives. -->
  <arg name="initial_pose" default="[0.0, 0.0, 0.0]"/>
  <arg name="transform_tolerance_s" default="0.1"/>

  <node pkg="nodelet" type="nodelet" name="localization" args="load trinocular_nbv/localization $(arg manager)"
        output="screen">
    <rosparam file="$(arg config)" command="load"/>
    <rosparam param="initial_pose" subst_value="true">$(arg initial_pose)</rosparam>
    <param name="transform_tolerance_s" value="$(arg transform_tolerance_s)"/>
  </node>
</launch>
