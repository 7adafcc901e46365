# Localization defaults (trinocular_nbv/localization): each local map is registered against the global map
# with MRPT ICP from the odometry guess; an accepted registration moves map -> odom, a rejected one keeps it.

# Frames (REP 105): the nodelet broadcasts map_frame -> odom_frame; odom_frame -> base_frame is needed only to
# resolve an initial pose. Defaults map, odom, base_link.
map_frame: map
odom_frame: odom
base_frame: base_link
# Pose of base_frame in map_frame [x_m, y_m, yaw_rad], used until an initialpose message arrives (in
# simulation the simulator publishes the world's start there). Default [0.0, 0.0, 0.0].
initial_pose: [0.0, 0.0, 0.0]
# Rate of the map -> odom broadcast [Hz]. Default 20.
tf_rate_hz: 20.0
# map -> odom is stamped this far in the future, like amcl's, so lookups slightly ahead of a broadcast
# succeed [s]. Default 0.1.
transform_tolerance_s: 0.1
# Local maps with more points are dropped before conversion. Default 2000000.
max_points: 2000000

# The 2D scan of a local map: points with min_obstacle_height_m <= z <= max_obstacle_height_m (local frame)
# thinned to one per scan_cell_m cell [m]; finer than the reference's cells, so that a door jamb's 10 cm end
# face, often the only feature along a corridor, has several points to match. Defaults 0.05, 2.0, 0.02.
min_obstacle_height_m: 0.05
max_obstacle_height_m: 2.0
scan_cell_m: 0.02
# Least points of a scan cell that counts: a surface puts dozens of points into a cell, a wrong stereo match
# scatters single ones. Default 3.
min_cell_points: 3
# A rejected local map is a misfit when at least misfit_min_free_fraction of its obstacle points, placed at
# the odometry guess, lie deep in space the map holds free (every cell within misfit_margin_m [m] free):
# walls where the map saw none, as after a kidnap; a featureless view, a view of new ground or a guess a few
# cm off is none. Defaults 0.2, 0.15.
misfit_min_free_fraction: 0.2
misfit_margin_m: 0.15
# Misfits in a row after which the localization reports LOST (ERROR diagnostic, `lost` in the report) until
# a local map fits again or an initial pose is given. One may have a passing cause. 0: never. Default 2.
lost_after_misfits: 2

# MRPT ICP (classic point-to-point, shrinking thresholds).
# Iteration cap of all threshold stages together. Default 200.
icp_max_iterations: 200
# Initial correspondence distance: sets the convergence basin (1.1 m at 1.0 in test_local_map_registration),
# and how far unseen parts of a local map may be pulled onto known walls; odometry between stops errs by
# centimetres [m]. Default 0.3.
icp_threshold_dist_start_m: 0.3
# ICP stops once the shrinking correspondence distance falls below this [m]. Default 0.05.
icp_threshold_dist_end_m: 0.05
# Extra correspondence distance per metre of range [rad]. Default 0.05.
icp_threshold_ang_rad: 0.05
# Factor in (0, 1) that shrinks the thresholds at each convergence. Default 0.5.
icp_alfa: 0.5
# Use every n-th local point for correspondences (>= 1). Default 2.
icp_decimation: 2

# Refinement (point-to-line residuals, point-to-point at global points without a normal), information matrix
# and covariance.
# A local point matches the nearest global point within this distance [m]. Default 0.1.
match_distance_m: 0.1
# A global point without a normal of its own (see reference_cell_m) gets the PCA normal of its neighbours
# within normal_radius_m (or of its normal_neighbours nearest, >= 3, where fewer than three are that near)
# if their minor scatter axis is below max_line_ratio (0, 1] times the major one, else a point-to-point
# residual: a door jamb's 10 cm end face must not borrow the wall across the door as its line [m].
# Defaults 8, 0.12, 0.1.
normal_neighbours: 8
normal_radius_m: 0.12
max_line_ratio: 0.1
# Gauss-Newton steps after ICP, from ICP's pose and from the odometry guess (0 = off). Default 20.
refinement_iterations: 20
# Scale of the Cauchy weight of each residual in the refinement: a surface seen for the first time near a
# known one (centimetres off) must not pull the pose [m]. Default 0.01.
robust_scale_m: 0.01
# Of the two refined poses the lower robust cost wins; a local point without a global partner that falls
# into space the map has seen free costs this many times one in unknown space (>= 1): along a corridor a
# pose slid toward the known part matches more of the newly seen walls, but puts the door jambs into door
# openings seen free. Default 10.
free_space_penalty: 10.0
# Floor of the residual sigma that scales the covariance [m]. Default 0.005.
min_residual_sigma_m: 0.005
# Standard deviation given to a direction the geometry does not constrain; also on the diagonal of the
# covariance reported for a rejected registration [m; yaw: m of arc at the RMS radius]. Default 10.0.
unconstrained_sigma_m: 10.0

# Acceptance: a registration failing any of these is rejected (odometry kept, the local map not inserted).
# Least fraction of local points with an ICP correspondence (MRPT goodness) [0, 1]; low, because every stop
# of an exploration sees much that is new (the other thresholds decide trust). Default 0.2.
min_goodness: 0.2
# Least local points matched within match_distance_m (>= 3); also the least points of a first local map.
# Default 50.
min_matched_points: 50
# Largest correction from the odometry guess [m], [rad] (15 deg): a 1 m / 30 deg kidnap is refused.
# Defaults 0.5, 0.2618.
max_correction_m: 0.5
max_correction_rad: 0.2618
# Least smallest normalised eigenvalue of the information matrix (about the fraction of matched points that
# constrain the weakest direction): one straight wall gives ~0.001 (an office corridor with its door jambs
# cut out 0.001 to 0.005), a corridor stop whose only features are two door jambs 0.02 to 0.05, an L with a
# 10 % side ~0.1. Default 0.01.
min_information_eigenvalue: 0.01

# Half-width of the square around the odometry guess whose reference points go into the ICP; must exceed
# the sensor's range (3 m) plus the largest correction, and keeps the ICP's cost independent of the map's
# size [m]. Default 5.0.
reference_radius_m: 5.0
# Views (of any local map) that must have seen a reference cell before ICP uses it: wrong stereo matches
# rarely repeat. While fewer than 4 * min_matched_points such cells lie near the guess (a young map), all
# cells are used. Default 2.
reference_min_views: 2
# Edge of the reference's cells, one registered obstacle point each, with the normal of the local map's
# points in the cell where they lie along a line; a later local map that sees a cell from the same side and
# nearer (below 0.8 of the range) replaces it, since stereo depth noise grows steeply with range [m].
# Default 0.05.
reference_cell_m: 0.05
