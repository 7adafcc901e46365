<!-- The cloud filter nodelet in an existing manager. -->
<launch>
  <arg name="manager"/>
  <arg name="config" default="$(find trinocular_nbv)/config/cloud_filter.yaml"/>
  <arg name="target_frame" default="base_link"/>

  <node pkg="nodelet" type="nodelet" name="cloud_filter" args="load trinocular_nbv/cloud_filter $(arg manager)"
        output="screen">
    <rosparam file="$(arg config)" command="load"/>
    <param name="target_frame" value="$(arg target_frame)"/>
  </node>
</launch>
