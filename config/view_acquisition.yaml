# View acquisition defaults (trinocular_nbv/view_acquisition): the AcquireView action's sweep when a goal
# has pan_step_rad = 0, and how the head's settling, the clouds and the standstill are judged.
# Angles follow the URDF joints: pan positive to the left (about z up), tilt positive down (about y).

# Pan range of the default sweep [rad]. Default: the pan joint's limits from robot_description
# (+-2.7 for urdf/trinocular_robot.urdf); set both to sweep less.
# pan_min_rad: -2.7
# pan_max_rad: 2.7
# Largest spacing of neighbouring pan angles; the plan spaces the views evenly from pan_min_rad to
# pan_max_rad, both included. With the 50 degree (0.873 rad) field of view, 0.6 rad leaves neighbouring
# views overlapping by a third [rad]. Default 0.6.
pan_step_rad: 0.6
# Tilt of the default sweep, positive down: at 0.35 rad the view (38 degrees high) of the sensor, 0.9 m up,
# spans from the floor 1.1 m ahead, for free space, to the horizontal, so walls and obstacles are seen up to
# about the sensor's height [rad]. Default 0.35.
tilt_rad: 0.35

# The head is at a view when joint_states stays within settle_tolerance_rad of the command on both joints
# for settle_time_s, with reported speeds below settle_tolerance_rad / settle_time_s.
# Defaults 0.01 rad, 0.2 s.
settle_tolerance_rad: 0.01
settle_time_s: 0.2
# Clouds assembled per view, the first stamped after the head settled. Default 1.
clouds_per_view: 1
# Longest wait for the head to settle at a view, and for each cloud after it (ROS time; a ROS clock that
# stops for this long in wall time ends the wait too). The sweep aborts after it [s]. Default 15.
view_timeout_s: 15.0
# A view is empty (nothing within the sensor's range, as in a large hall) when this many camera frames
# (trinocular/left/camera_info) stamped after the head settled brought no cloud: the sweep goes on without
# it. Without frames the wait above aborts the sweep. Default 10.
empty_view_frames: 10
# Longest wait for a transform at a cloud's stamp; the sweep aborts after it [s]. Default 0.5.
tf_timeout_s: 0.5
# Clouds with more points are dropped as invalid. Default 2000000.
max_points: 2000000

# Frames: the local map's pose is odom_frame -> base_frame at the first view; its points are in the base
# frame at that pose; sensor_frame is the origin of the rays. Defaults odom, base_link,
# left_camera_optical_frame.
odom_frame: odom
base_frame: base_link
sensor_frame: left_camera_optical_frame
# Joint names in joint_states and robot_description. Defaults pan_joint, tilt_joint.
pan_joint: pan_joint
tilt_joint: tilt_joint

# Pan the head returns to after a sweep, so the robot drives looking ahead [rad]. Default 0.
return_pan_rad: 0.0
# The robot must stand still: a base pose (tf odom_frame -> base_frame at a cloud's stamp) further than
# this from the first view's aborts the sweep ("robot moved") [m], [rad]. Defaults 0.02, 0.02.
max_base_motion_m: 0.02
max_base_motion_rad: 0.02
