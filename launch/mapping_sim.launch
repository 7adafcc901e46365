<!-- Mapping and localization on top of the simulated sensing chain, all in one nodelet manager:
     view acquisition (the AcquireView action), ICP localization, the grid and voxel maps and the
     next-view planner (call planner/plan).
     Drive the base with cmd_vel, then call acquire_view at each stop. -->
<launch>
  <arg name="world" default="$(find trinocular_nbv)/worlds/office.yaml"/>
  <arg name="rviz" default="false"/>
  <arg name="use_sim_time" default="true"/>
  <!-- Simulated seconds per wall second (0: as fast as possible). -->
  <arg name="real_time_factor" default="1.0"/>
  <arg name="seed" default="1"/>
  <arg name="manager" default="trinocular_manager"/>
  <!-- The planner's decision: fuzzy, nearest_frontier or gain_distance, and the fuzzy weights. -->
  <arg name="strategy" default="fuzzy"/>
  <arg name="w1" default="0.5"/>
  <arg name="w2" default="0.5"/>

  <include file="$(find trinocular_nbv)/launch/sensor_sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/view_acquisition.launch">
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/localization.launch">
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/mapping.launch">
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/planner.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="strategy" value="$(arg strategy)"/>
    <arg name="w1" value="$(arg w1)"/>
    <arg name="w2" value="$(arg w2)"/>
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find trinocular_nbv)/rviz/mapping.rviz"/>
</launch>
