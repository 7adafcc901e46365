# Next-view planner defaults (trinocular_nbv/planner). The decision keys are live-tunable with
# dynamic_reconfigure (cfg/Planner.cfg, same names).

# Frames: the map the plan is made in, and the robot whose pose in it tf gives. Defaults map, base_link.
map_frame: map
base_frame: base_link
# Plan on every new map as well as on ~plan. Default false (an exploration executive calls ~plan).
plan_on_map: false
# At most this many candidate arrows in ~markers, the best scores first. Default 300.
max_markers: 300
# Maps with more cells are refused before any copy (5000 x 5000: 250 m square at 5 cm). Default 25000000.
max_map_cells: 25000000
# The target E: either [x, y] in the map frame, or target_range_m and target_bearing_rad from the robot's
# pose at the first plan (the start), or a geometry_msgs/PoseStamped on `target`; none: full exploration.
# target: [13.0, 6.5]
# target_range_m: 10.0
# target_bearing_rad: 0.3

# Decision (ALGORITHM.md section 4, step 4). fuzzy (the paper), nearest_frontier (Yamauchi, as explore_lite
# scores it) or gain_distance (Gonzalez-Banos and Latombe: A * exp(-lambda L)). Default fuzzy.
strategy: fuzzy
# Weights (exponents) of G1, map expansion, and G2, reach the target; a larger weight makes its goal
# matter more. Ignored when pairwise_comparison is set. Defaults 0.5, 0.5.
w1: 0.5
w2: 0.5
# Saaty AHP pairwise comparison of (G1, G2), row by row: [1, a, 1/a, 1] with a the importance of G1 over G2;
# refused when not positive and reciprocal or its consistency ratio exceeds max_consistency_ratio.
# Default: unset (w1, w2 used).
# pairwise_comparison: [1.0, 3.0, 0.3333333, 1.0]
max_consistency_ratio: 0.1
# Memberships mu_G1 = 1 / (1 + exp(-d1 (A/A_max - C1))), mu_G2 = 1 / (1 + exp(-d2 (D_min/D - C2))).
# Defaults C1 = C2 = 0.5, d1 = d2 = 10 (the paper plots 5, 10, 20).
c1: 0.5
c2: 0.5
d1: 10.0
d2: 10.0
# gain_distance: lambda [1/m]. Default 0.5.
lambda_per_m: 0.5
# nearest_frontier: explore_lite's cost potential_scale * L - gain_scale * A. Defaults 3.0 [1/m], 0.0 [1/cell].
potential_scale_per_m: 3.0
gain_scale_per_cell: 0.0
# Exploration is complete when no candidate would reveal more than this [cells]. Default 40 (0.1 m^2).
min_gain_cells: 40.0

# Positioning (step 2): the round footprint on known-empty cells, this far from occupied ones, shifted
# by at most max_shift_m in shift_step_m rings when it does not fit. Defaults 0.18, 0.05, 0.5, 0.05 [m].
robot_radius_m: 0.18
clearance_m: 0.05
max_shift_m: 0.5
shift_step_m: 0.05
# Positioning prefers a position (within max_shift_m) with only known-empty cells this far around, else
# takes the first valid one: a surface nearer to the panning sensor than the triangulation's min_range_m
# (0.4 m, the sensor 0.1 m off the pan axis) yields wrongly matched points behind it; the mapper drops the
# directions of mapped ones (blind_range_m), unseen ones it cannot know. 0 turns it off. Default 0.55 [m].
view_clearance_m: 0.55

# Sensor data prediction (step 3): range [m], camera field [rad], the head's pan half-range [rad]; the
# field widened by the pan range (default: a full circle). min_range_m is the triangulation's: nearer
# cells, the robot's own footprint among them, are never measured, so they must not count as gain.
# Defaults 3.0, 0.4, 0.8727 (50 deg), 2.7.
max_range_m: 3.0
min_range_m: 0.4
fov_rad: 0.8727
pan_half_range_rad: 2.7
# Prediction cells of coarsening x coarsening map cells: 2 is about 2 times faster, but closes gaps narrower
# than 2 cells and puts A_k typically 4-11 % off. Default 1.
coarsening: 1
# When the field misses more than a cell at range (the default misses 0.6 deg, 3 cm at 3 m: not), headings
# +- k * heading_step_rad (k up to heading_tries) are tried too. Defaults 0.35 rad, 2.
heading_step_rad: 0.35
heading_tries: 2

# Candidate generation (step 1; rules in include/trinocular_nbv/core/candidate_generator.h).
# Boundary segments smaller than this are noise [cells]. Default 5.
min_segment_cells: 5
# Longer boundary segments are split [m]. Default 2.0.
max_segment_extent_m: 2.0
# Map-expansion poses stand back from each boundary piece by each of these [m]. Default [0.6, 1.0, 1.5].
standoff_distances_m: [0.6, 1.0, 1.5]
# Line features: shortest wall run [m], least angle between two lines counted non-parallel [rad], least
# length of each that a localization pose must see [m]. Defaults 0.5, 0.5236 (30 deg), 0.4.
min_line_length_m: 0.5
min_line_angle_rad: 0.5236
min_visible_length_m: 0.4
# Localization poses stand back from corners by these [m], plus a lattice of this spacing within this radius
# of the robot [m]; at most max_localization_candidates. Defaults [0.8, 1.5], 1.0, 3.0, 24.
corner_standoff_distances_m: [0.8, 1.5]
lattice_spacing_m: 1.0
lattice_radius_m: 3.0
max_localization_candidates: 24
