<!-- The exploration executive in an existing manager: the explore action (trinocular_nbv/ExploreAction);
     uses acquire_view, planner/plan and move_base; exploration/state and exploration/progress out. -->
<launch>
  <arg name="manager"/>
  <arg name="robot_radius_m" default="0.25"/>

  <node pkg="nodelet" type="nodelet" name="exploration" args="load trinocular_nbv/exploration $(arg manager)"
        output="screen">
    <!-- Frames of the map and the robot. -->
    <param name="map_frame" value="map"/>
    <param name="base_frame" value="base_link"/>
    <!-- Footprint for the target check (as the planner's) [m]. -->
    <param name="robot_radius_m" value="$(arg robot_radius_m)"/>
    <param name="clearance_m" value="0.05"/>
    <!-- A view, and a drive, taking longer fail the exploration [s, wall time]. -->
    <param name="view_timeout_s" value="120.0"/>
    <param name="navigation_timeout_s" value="300.0"/>
    <!-- Views within this distance of an aborted goal are not chosen again [m]. -->
    <param name="blacklist_radius_m" value="0.5"/>
    <!-- This many aborted goals in a row end the exploration (no reachable view). -->
    <param name="max_consecutive_aborts" value="5"/>
  </node>
</launch>
