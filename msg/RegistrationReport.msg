# The localization's verdict on one local map: where it was registered, how well, and whether it was
# accepted (then the map -> odom transform was updated and the mapper inserts it).

# stamp: the local map's stamp; frame_id: the map frame
Header header
# True when every threshold was met, or for the first local map of an empty global map (bootstrap)
bool accepted
# Empty when accepted, else why it was rejected
string reason
# True when the global map was empty: the local map was placed at its odometry pose, not registered
bool bootstrap
# When rejected: the share of the local map's obstacle points that, at the odometry guess, lie deep in space
# the map holds free (0 otherwise); a misfit when at least ~misfit_min_free_fraction: walls where the map saw
# none, a sign the pose is wrong (a featureless view or one of new ground is no misfit)
float64 free_fraction_at_guess
bool misfit
# Misfits in a row, this one included
uint32 consecutive_misfits
# True once ~lost_after_misfits misfits came in a row: the pose is not trusted, planning should stop until a
# local map fits again or an initial pose is given
bool lost
# Registered base pose at capture in the map frame; the odometry guess when rejected or bootstrap.
# Covariance over (x, y, z, roll, pitch, yaw), row-major; z, roll and pitch are not estimated (large).
geometry_msgs/PoseWithCovariance pose
# The odometry guess in the map frame (the previous map -> odom applied to the capture pose)
geometry_msgs/Pose guess
# MRPT ICP goodness: fraction of local points with a correspondence [0, 1]
float64 goodness
# Local points matched within the match distance after registration
uint32 matched_points
# 2D obstacle points of the local and of the global map used for the registration
uint32 local_points
uint32 map_points
# Normalised eigenvalues (ascending) of the 2D point-to-line information matrix, in [0, 1]
float64[3] information_eigenvalues
# Smallest eigenvalue above the threshold: the geometry constrains x, y and yaw
bool constrains_all_dof
# Correction of the registration from the odometry guess [m], [rad]
float64 correction_m
float64 correction_rad
# RMS point-to-line residual of the matched points [m]
float64 rms_residual_m
uint32 iterations
