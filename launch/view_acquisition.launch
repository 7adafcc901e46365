<!-- The view acquisition nodelet (AcquireView action on acquire_view, LocalMap on local_map) in an
     existing manager. The defaults are in config/view_acquisition.yaml. -->
<launch>
  <arg name="manager"/>
  <arg name="config" default="$(find trinocular_nbv)/config/view_acquisition.yaml"/>

  <node pkg="nodelet" type="nodelet" name="view_acquisition" args="load trinocular_nbv/view_acquisition $(arg manager)"
        output="screen">
    <rosparam file="$(arg config)" command="load"/>
  </node>
</launch>
