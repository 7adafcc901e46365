# Simulator defaults (trinocular_nbv/simulator). The head geometry comes from robot_description
# (urdf/trinocular_robot.urdf); everything about image formation is here.

# Simulation steps per second of simulated time [Hz]: each step moves head and base and publishes /clock,
# joint_states, odom, the odom -> base_link tf and sim/true_pose. At least frame_rate_hz, at most 1000. Default 50.
physics_rate_hz: 50.0
# Stereo pairs rendered per second of simulated time, at the first step at or after each frame time, and only
# while the images have subscribers [Hz]. Default 5.
frame_rate_hz: 5.0
# Seed of the image noise. Default 1.
seed: 1
# Drive /clock from the simulation (needs /use_sim_time true). Default false.
publish_clock: false
# Simulated seconds per wall second when driving /clock. 0 runs as fast as rendering allows while the images
# have subscribers; without them a step is nearly free, so the loop then sleeps a quarter step per step
# (about 4x real time) rather than spin. Default 1.
real_time_factor: 1.0

# Frames (REP 105). odom and the odom -> base_link tf use odom_frame and base_frame; sim/true_pose and
# initialpose use map_frame, which coincides with the world frame. Defaults odom, base_link, map.
odom_frame: odom
base_frame: base_link
map_frame: map
# Publish the world's start pose once, latched, on initialpose (geometry_msgs/PoseWithCovarianceStamped in
# map_frame, stamped with the first simulated time): the simulated operator's "2D Pose Estimate" that the
# localization starts from. Default true.
publish_initial_pose: true
# Standard deviations put on initialpose for x and y [m] and for the heading [rad]. Defaults 0.05 and 0.05.
initial_pose_sigma_m: 0.05
initial_pose_sigma_rad: 0.05

# Differential-drive base (DiffDriveBase), commanded by cmd_vel (linear.x, angular.z).
# Speed limits: commands beyond them are clamped [m/s], [rad/s]. Defaults 0.5 and 1.5.
max_linear_speed_m_s: 0.5
max_angular_speed_rad_s: 1.5
# Acceleration limits the velocities ramp with [m/s^2], [rad/s^2]. Defaults 0.5 and 2.0.
max_linear_accel_m_s2: 0.5
max_angular_accel_rad_s2: 2.0
# Radius of the circular footprint (the base cylinder of urdf/trinocular_robot.urdf); motion into a solid stops
# the base at the contact (sim/contact) [m]. Default 0.18.
robot_radius_m: 0.18
# The base brakes to rest when no cmd_vel came for this long (simulated time) [s]. Default 0.5.
command_timeout_s: 0.5
# Wheel odometry noise, per metre travelled (rotation in place is measured exactly). For a step of true
# length ds and turn dθ the odometry measures
#   ds * (1 + odom_scale_error) + odom_distance_noise * sqrt(|ds|) * n1   and
#   dθ + odom_heading_bias_rad_per_m * ds + odom_heading_noise_rad_per_sqrt_m * sqrt(|ds|) * n2.
# With the defaults: about 2.8 % of the distance and 2 degrees rms after 1 m. odom's pose covariance is the
# model's mean-square error for the distance travelled D: x and y each (k D)^2 + sd^2 D + (b D^2 / 2)^2 +
# sh^2 D^3 / 3, yaw (b D)^2 + sh^2 D (k, sd, b, sh the four values below, in that order).
# Systematic distance error, a fraction of the distance, within (-1, 1) [-]. Default 0.02.
odom_scale_error: 0.02
# Random distance error, standard deviation per sqrt(metre) [sqrt(m)]. Default 0.02.
odom_distance_noise: 0.02
# Systematic heading drift per metre travelled [rad/m]. Default 0.0087 (0.5 deg/m).
odom_heading_bias_rad_per_m: 0.0087
# Random heading error, standard deviation per sqrt(metre) [rad/sqrt(m)]. Default 0.0338 (1.94 deg).
odom_heading_noise_rad_per_sqrt_m: 0.0338
# Seed of the odometry noise, a non-negative integer. Default 1.
odom_seed: 1

# Camera image size [px]: 640x480 (default) or 1280x1024.
width_px: 640
height_px: 480
# Horizontal field of view of both cameras [rad]. Default 0.8727 (50 degrees).
hfov_rad: 0.8726646259971648
# Optional plumb_bob lens distortion k1 k2 p1 p2 k3 of both cameras; zeros publish rectified images.
distortion: [0.0, 0.0, 0.0, 0.0, 0.0]
# Number of laser stripes. Default 31.
stripe_count: 31
# Field across which the stripes are spread, evenly in angle [rad]. Default 0.8727 (50 degrees).
projector_hfov_rad: 0.8726646259971648
# Rays longer than this see nothing [m]. Default 12.
max_render_distance_m: 12.0

# Noise model. Grey value = ambient + stripe * (1 + speckle) + read noise, rounded, clipped to 0..255.
# Gaussian read noise sigma [grey levels]. Default 2.
read_noise_grey: 2.0
# Stripe peak at 1 m and normal incidence; falls off as 1/Z^2 and with the cosine of incidence [grey levels]. Default 220.
stripe_peak_grey_at_1m: 220.0
# Sigma of the stripe's Gaussian cross-profile in focus [px]. Default 1.0.
stripe_sigma_px: 1.0
# Distance in focus [m]; the profile widens away from it. Default 1.2.
focus_distance_m: 1.2
# Blur sigma added per diopter of defocus, |1/Z - 1/focus| [px m]; added in quadrature. Default 0.6.
defocus_px_per_diopter: 0.6
# Ambient texture range [grey levels]. Defaults 20 and 60.
ambient_min_grey: 20.0
ambient_max_grey: 60.0
# Cell size of the procedural surface texture [m]. Default 0.04.
texture_cell_m: 0.04
# Multiplicative speckle of the laser light, sigma as a fraction, independent per pixel and camera. Default 0.1.
speckle_fraction: 0.10
