<!-- The next-view planner nodelet in an existing manager: map (+ map_updates), tf (map -> base_link) and
     an optional target in; planner/goal, planner/pan_command, planner/candidates, planner/markers,
     planner/status out; planner/plan and planner/reset services. -->
<launch>
  <arg name="manager"/>
  <arg name="config" default="$(find trinocular_nbv)/config/planner.yaml"/>
  <arg name="strategy" default="fuzzy"/>
  <arg name="w1" default="0.5"/>
  <arg name="w2" default="0.5"/>

  <node pkg="nodelet" type="nodelet" name="planner" args="load trinocular_nbv/planner $(arg manager)"
        output="screen">
    <rosparam file="$(arg config)" command="load"/>
    <param name="strategy" value="$(arg strategy)"/>
    <param name="w1" value="$(arg w1)"/>
    <param name="w2" value="$(arg w2)"/>
  </node>
</launch>
