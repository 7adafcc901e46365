<!-- Headless sensing-chain demo: the simulated chain plus a script that sweeps the head, measures the
     range accuracy and draws a picture; it returns when the script is done. -->
<launch>
  <arg name="world" default="$(find trinocular_nbv)/worlds/office.yaml"/>
  <arg name="output_dir" default="$(env PWD)/demo_output"/>
  <arg name="rviz" default="false"/>

  <include file="$(find trinocular_nbv)/launch/sensor_sim.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="real_time_factor" value="0"/>
  </include>
  <node pkg="trinocular_nbv" type="sensing_demo.py" name="sensing_demo" output="screen" required="true">
    <param name="world_file" value="$(arg world)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
  </node>
</launch>
