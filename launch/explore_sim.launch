<!-- The main job: an autonomous exploration in the simulator, headless by default and faster than real time.
     Returns by itself when exploration ends, leaving report.json, map.yaml + map.pgm, map.bt, exploration.png
     and coverage.png in output_dir.
       roslaunch trinocular_nbv explore_sim.launch world:=FILE|NAME mode:=full strategy:=fuzzy w1:=0.5 w2:=0.5
                 seed:=1 output_dir:=DIR rviz:=false -->
<launch>
  <!-- A world file (worlds/README.md), or the name of a shipped one: office, simple_room, clutter -->
  <arg name="world" default="office"/>
  <arg name="world_file" value="$(eval arg('world') if '/' in arg('world') or arg('world').endswith('.yaml')
                                 else find('trinocular_nbv') + '/worlds/' + arg('world') + '.yaml')"/>
  <!-- target (go to the world's target) or full (until no view reveals enough); empty: target when the world
       has one -->
  <arg name="mode" default=""/>
  <arg name="strategy" default="fuzzy"/>
  <arg name="w1" default="0.5"/>
  <arg name="w2" default="0.5"/>
  <arg name="seed" default="1"/>
  <arg name="output_dir" default="$(env HOME)/.ros/trinocular_nbv/exploration"/>
  <arg name="rviz" default="false"/>
  <!-- Simulated seconds per wall second (0: as fast as possible). -->
  <arg name="real_time_factor" default="0"/>
  <arg name="max_views" default="60"/>
  <arg name="manager" default="trinocular_manager"/>

  <include file="$(find trinocular_nbv)/launch/mapping_sim.launch">
    <arg name="world" value="$(arg world_file)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="manager" value="$(arg manager)"/>
    <arg name="strategy" value="$(arg strategy)"/>
    <arg name="w1" value="$(arg w1)"/>
    <arg name="w2" value="$(arg w2)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/navigation.launch">
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/exploration.launch">
    <arg name="manager" value="$(arg manager)"/>
  </include>

  <node pkg="trinocular_nbv" type="explore_mission.py" name="explore_mission" output="screen" required="true">
    <param name="world" value="$(arg world_file)"/>
    <param name="mode" value="$(arg mode)"/>
    <param name="strategy" value="$(arg strategy)"/>
    <param name="w1" value="$(arg w1)"/>
    <param name="w2" value="$(arg w2)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="max_views" value="$(arg max_views)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find trinocular_nbv)/rviz/exploration.rviz"/>
</launch>
