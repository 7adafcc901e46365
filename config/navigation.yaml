# Navigation defaults (trinocular_nbv/navigation): the move_base action server of the simulated robot, a
# planner on the latest map and a pure-pursuit path follower publishing cmd_vel.

# Frames: the map the goals are planned in (goals in any frame tf can move to it), and the robot whose pose
# in it tf gives (map -> base_link). Defaults map, base_link.
map_frame: map
base_frame: base_link

# --- Planning (GridNavigator: A* over the cells where the round footprint fits, unseen counts as obstacle) ---
# Radius of the round footprint, as the base cylinder of urdf/trinocular_robot.urdf [m]. Default 0.18.
robot_radius_m: 0.18
# Distance kept from occupied cells beyond the footprint; it also absorbs the cell-centre discretisation
# and the follower's corner cutting (a few centimetres) [m]. Default 0.05.
clearance_m: 0.05
# The footprint must lie on known-empty cells (true), or may overhang unseen ones (false; the centre cell
# must still be empty and the clearance from occupied cells holds). Default true.
unseen_is_obstacle: true
# A robot whose own cell is not valid (right after a scan its footprint is partly unseen) may leave through
# non-occupied cells within this distance; at most 2 * robot_radius_m [m]. Default robot_radius_m + clearance_m.
start_escape_radius_m: 0.30
# Maps with more cells are refused before any copy (5000 x 5000: 250 m square at 5 cm). Default 25000000.
max_map_cells: 25000000
# Replan this often while driving (0: only when the goal arrives and, with replan_on_map, on map changes) [Hz].
# At most control_rate_hz. Default 1.
replan_rate_hz: 1.0
# Replan at once when map or map_updates changes the map. Default true.
replan_on_map: true
# A goal is aborted when no path was found for this long (0: at the first failed plan); within it the robot
# keeps the previous path and the planner retries [s]. Default 1.
planner_patience_s: 1.0

# --- Following (PathFollower: pure pursuit, turning in place, final heading) ---
# Rate of the control loop: cmd_vel, feedback and the checks (ROS time) [Hz]. Within [1, 100]. Default 10.
control_rate_hz: 10.0
# Forward speed limit; the robot never reverses [m/s]. Default 0.3.
max_linear_mps: 0.3
# Turn rate limit [rad/s]. Default 1.0.
max_angular_rps: 1.0
# Distance along the path to the point the robot steers to: shorter follows corners more closely, longer
# steers more smoothly [m]. Default 0.3.
lookahead_m: 0.3
# The goal position is reached within this distance [m]. Default 0.05.
goal_tolerance_m: 0.05
# At the goal position the robot turns in place to the goal heading within this [rad]. Default 0.05.
yaw_tolerance_rad: 0.05
# The robot stops and turns in place while the point it steers to is more than this off its heading (a goal
# behind it, a sharp corner), until within half of it [rad]. Default 0.8.
turn_in_place_rad: 0.8
# Turn rate per radian of heading error when turning in place, clamped to max_angular_rps [1/s]. Default 2.0.
angular_gain_per_s: 2.0
# Within this distance of the goal the forward speed falls linearly to min_linear_mps [m]. Default 0.5.
slowdown_distance_m: 0.5
# Lowest forward speed while driving, so the last centimetres do not take forever [m/s]. Default 0.03.
min_linear_mps: 0.03
# A waypoint where the path turns by more than this is a corner: the robot slows down to it, steers to it
# rather than past it and turns in place there, so it does not cut the corner (plain pure pursuit cuts a right
# angle by 6 cm, more than clearance_m); pi: no corners [rad]. Default 0.3.
corner_angle_rad: 0.3
# The robot is at a corner once its projection on the path is within this of it: about how far it cuts
# corners. In (0, lookahead_m] [m]. Default 0.02.
corner_tolerance_m: 0.02
# At the start of a path and at each corner the robot turns in place until the lookahead point lies within
# this of its heading. In (0, turn_in_place_rad] [rad]. Default 0.1.
leg_heading_tolerance_rad: 0.1

# --- Blocked, lost ---
# A goal is aborted when the robot neither moved progress_distance_m nor turned progress_angle_rad within
# progress_timeout_s (ROS time). Defaults 10 s, 0.05 m, 0.2 rad.
progress_timeout_s: 10.0
progress_distance_m: 0.05
progress_angle_rad: 0.2
# std_msgs/Bool topic that turns true when the base touches a solid (the simulator's, latched); a goal is
# aborted when it turns true. Empty: none (a robot without a bumper topic). Default sim/contact.
contact_topic: sim/contact
# After a contact the base backs away this far, against its last drive direction, at backoff_speed_mps;
# a goal arriving meanwhile waits. 0: no back-off [m], [m/s]. Defaults 0.1, 0.1.
backoff_distance_m: 0.1
backoff_speed_mps: 0.1
# A goal is aborted when the robot pose in tf is missing or older than this for this long [s]. Default 1.
pose_timeout_s: 1.0
# Longest wait for the transform of a goal into map_frame (at the latest time, as move_base) [s]. Default 0.2.
tf_timeout_s: 0.2
