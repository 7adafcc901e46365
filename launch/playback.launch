<!-- The processing pipeline on a bag recorded by launch/record.launch, on the bag's clock (rosbag play clock,
     /use_sim_time): stripe triangulation, cloud filter, view acquisition (sweeping on the recorded acquire_view
     goals), localization and mapping in one manager. The recorded /tf is relayed without map -> odom, which
     the localization broadcasts again; /tf_static and the latched topics are replayed as recorded.
       roslaunch trinocular_nbv playback.launch bag:=FILE [rate:=1.0] [loop:=true] [rviz:=true] -->
<launch>
  <!-- The bag to play (required; empty only for the launch file checks). -->
  <arg name="bag" default=""/>
  <!-- Bag seconds per wall second; lower it when the machine cannot keep up with the triangulation. -->
  <arg name="rate" default="1.0"/>
  <!-- Wall seconds between advertising the bag's topics and playing them, for the pipeline to come up. -->
  <arg name="start_delay_s" default="5.0"/>
  <!-- Play the bag again and again: the clock jumps back at every start, and the pipeline resets its state. -->
  <arg name="loop" default="false"/>
  <!-- Start paused; the player's pause_playback service (std_srvs/SetBool, false) starts it. -->
  <arg name="paused" default="false"/>
  <!-- Child frames of the recorded tf that the pipeline broadcasts itself. -->
  <arg name="remove_child_frames" default="[odom]"/>
  <arg name="rviz" default="false"/>
  <arg name="manager" default="trinocular_manager"/>

  <arg if="$(arg paused)" name="pause_option" value="--pause"/>
  <arg unless="$(arg paused)" name="pause_option" value=""/>
  <arg if="$(arg loop)" name="loop_option" value="--loop"/>
  <arg unless="$(arg loop)" name="loop_option" value=""/>

  <param name="/use_sim_time" value="true"/>
  <param name="robot_description" textfile="$(find trinocular_nbv)/urdf/trinocular_robot.urdf"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen">
    <param name="num_worker_threads" value="4"/>
  </node>
  <include file="$(find trinocular_nbv)/launch/stripe_triangulation.launch">
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <include file="$(find trinocular_nbv)/launch/cloud_filter.launch">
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

  <node pkg="trinocular_nbv" type="tf_remove_frames.py" name="tf_remove_frames" output="screen">
    <remap from="tf_in" to="/tf_recorded"/>
    <rosparam param="remove_child_frames" subst_value="true">$(arg remove_child_frames)</rosparam>
  </node>
  <node pkg="rosbag" type="play" name="player" output="screen"
        args="--clock --rate=$(arg rate) --delay=$(arg start_delay_s) $(arg pause_option) $(arg loop_option)
              $(arg bag) /tf:=/tf_recorded"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find trinocular_nbv)/rviz/exploration.rviz"/>
</launch>
