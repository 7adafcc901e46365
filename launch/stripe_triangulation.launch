<!-- The stripe triangulation nodelet in an existing manager. -->
<launch>
  <arg name="manager"/>
  <arg name="config" default="$(find trinocular_nbv)/config/stripe_triangulation.yaml"/>
  <arg name="approximate_sync" default="false"/>

  <node pkg="nodelet" type="nodelet" name="stripe_triangulation"
        args="load trinocular_nbv/stripe_triangulation $(arg manager)" output="screen">
    <rosparam file="$(arg config)" command="load"/>
    <param name="approximate_sync" value="$(arg approximate_sync)"/>
  </node>
</launch>
