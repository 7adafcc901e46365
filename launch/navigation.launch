<!-- The navigation nodelet in an existing manager: a move_base-compatible action server on move_base
     (move_base_msgs/MoveBaseAction). map (+ map_updates), tf (map -> base_link) and sim/contact in; cmd_vel,
     navigation/plan (nav_msgs/Path) out. The defaults are in config/navigation.yaml. -->
<launch>
  <arg name="manager"/>
  <arg name="config" default="$(find trinocular_nbv)/config/navigation.yaml"/>
  <arg name="max_linear_mps" default="0.3"/>
  <arg name="max_angular_rps" default="1.0"/>
  <!-- The bumper topic (std_msgs/Bool); empty for a robot without one. -->
  <arg name="contact_topic" default="sim/contact"/>

  <node pkg="nodelet" type="nodelet" name="navigation" args="load trinocular_nbv/navigation $(arg manager)"
        output="screen">
    <rosparam file="$(arg config)" command="load"/>
    <param name="max_linear_mps" value="$(arg max_linear_mps)"/>
    <param name="max_angular_rps" value="$(arg max_angular_rps)"/>
    <param name="contact_topic" value="$(arg contact_topic)"/>
  </node>
</launch>
