# One candidate view of the next-view planner (ALGORITHM.md section 4) and everything the planner learned
# about it, so a user can see why it was or was not chosen.

uint8 MAP_EXPANSION=0   # made from the occlusion boundary (the paper's S_m)
uint8 LOCALIZATION=1    # keeps at least two mapped, non-parallel structures in view (the paper's S_l)

# Robot position and sensor heading phi in the map frame [m, m, rad]; after positioning adjustments
geometry_msgs/Pose2D pose
uint8 kind
# A_k: unseen and occlusion-boundary cells predicted visible from the pose [cells]
float64 gain_cells
# D_k: straight-line distance from the pose to the target E; in full exploration, the path length [m]
float64 target_distance_m
# Length of the path from the robot through known-empty space [m]
float64 path_length_m
# Memberships of the map-expansion goal G1 and the reach-the-target goal G2, in [0, 1] (fuzzy strategy)
float64 mu_expansion
float64 mu_target
# mu_D = min(mu_G1^w1, mu_G2^w2) for the fuzzy strategy, the baseline's score otherwise; larger is better
float64 score
# True when the candidate was dropped (positioning, reachability, invalid values); the reason says why
bool rejected
string rejection
