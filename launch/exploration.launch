<!-- The exploration executive in an existing manager: the explore action (trinocular_nbv/ExploreAction);
     uses acquire_view, planner/plan and move_base; exploration/state and exploration/progress out. -->
<launch>
  <arg name="manager"/>
  <arg name="robot_radius_m" default="0.18"/>
  <arg name="server_timeout_s" default="60.0"/>
  <!-- The move_base-compatible action goals go to. -->
  <arg name="move_base" default="move_base"/>

  <node pkg="nodelet" type="nodelet" name="exploration" args="load trinocular_nbv/exploration $(arg manager)"
        output="screen">
    <remap from="move_base" to="$(arg move_base)"/>
    <!-- Frames of the map and the robot. -->
    <param name="map_frame" value="map"/>
    <param name="base_frame" value="base_link"/>
    <!-- Footprint for the target check (as the planner's) [m]. -->
    <param name="robot_radius_m" value="$(arg robot_radius_m)"/>
    <param name="clearance_m" value="0.05"/>
    <!-- A view, and a drive, taking longer fail the exploration [s, wall time]. -->
    <param name="view_timeout_s" value="120.0"/>
    <param name="navigation_timeout_s" value="300.0"/>
    <!-- At the start, acquire_view, move_base and planner/plan are awaited this long, with a warning every
         5 s [s, wall time]. -->
    <param name="server_timeout_s" value="$(arg server_timeout_s)"/>
    <!-- Odometry drifts between registrations (the simulator's heading noise of 2 deg per sqrt(m) puts the
         robot about 2.6 cm off sideways after 1.2 m, 10 cm after 3 m, against a clearance of 5 cm): a drive
         stops after max_leg_m since the last scan for a sweep to localize, then plans again. 0: never [m]. -->
    <param name="max_leg_m" value="1.2"/>
    <!-- When the localization reports LOST, planning pauses until an initial pose arrives on initialpose;
         after this long without one the exploration fails [s, wall time]. -->
    <param name="lost_timeout_s" value="300.0"/>
    <!-- Views within this distance of an aborted goal are not chosen again [m]. -->
    <param name="blacklist_radius_m" value="0.5"/>
    <!-- This many aborted goals in a row end the exploration (no reachable view). -->
    <param name="max_consecutive_aborts" value="5"/>
  </node>
</launch>
