<!-- The soak's system (bench/soak.py): explore_sim.launch without its one-shot mission, so one manager runs
     exploration after exploration. -->
<launch>
  <arg name="world" default="$(find trinocular_nbv)/worlds/office.yaml"/>
  <arg name="seed" default="1"/>
  <include file="$(find trinocular_nbv)/launch/mapping_sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="real_time_factor" value="0"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/navigation.launch">
    <arg name="manager" value="trinocular_manager"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/exploration.launch">
    <arg name="manager" value="trinocular_manager"/>
  </include>
</launch>
