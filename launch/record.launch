<!-- Records what the processing pipeline needs to run again on a bag (launch/playback.launch): the stereo
     images and camera_info, the projector calibration, joint_states, odom, tf and tf_static, the initial pose,
     and the acquire_view action's goal and cancel topics: a sweep happens on request, so the replayed view
     acquisition sweeps when the recorded goal comes. Not recorded: /clock (rosbag play clock makes it again),
     the pipeline's own outputs, and the simulator's ground truth (sim/*).
     Start it after the system (it subscribes to the images, so a simulator renders every frame while it runs);
     Ctrl-C closes the bag.
       roslaunch trinocular_nbv record.launch [bag:=FILE] -->
<launch>
  <!-- Path of the bag to write (.bag is added when missing); empty: trinocular_nbv_<date-time>.bag in ROS_HOME. -->
  <arg name="bag" default=""/>
  <!-- Bag times on the simulated clock, as the stamps inside the messages are. -->
  <arg name="use_sim_time" default="true"/>
  <!-- More topics, space separated (e.g. /sim/true_pose for evaluations). -->
  <arg name="extra_topics" default=""/>
  <!-- More rosbag record options, e.g. lz4 compression. -->
  <arg name="record_args" default=""/>

  <arg if="$(eval bag == '')" name="output_option" value="-o trinocular_nbv"/>
  <arg unless="$(eval bag == '')" name="output_option" value="-O $(arg bag)"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <node pkg="rosbag" type="record" name="record" output="screen"
        args="$(arg output_option) --buffsize=1024 $(arg record_args)
              /trinocular/left/image_raw /trinocular/right/image_raw
              /trinocular/left/camera_info /trinocular/right/camera_info /trinocular/projector_info
              /joint_states /odom /tf /tf_static /initialpose
              /acquire_view/goal /acquire_view/cancel $(arg extra_topics)"/>
</launch>
