# Mapping defaults (trinocular_nbv/mapping). Every accepted local map (a LocalMap paired by stamp with its
# RegistrationReport) goes into a 2D occupancy grid (unseen / empty / occupied) and a 3D OctoMap.

# Frame of the maps and of every output; must equal the RegistrationReport's frame. Default map.
map_frame: map
# Files written by ~save_map when its basename is empty: <basename>.yaml/.pgm (map_server) and
# <basename>.bt (OctoMap). A relative name is relative to the manager's working directory (~/.ros
# under roslaunch); only [A-Za-z0-9_./-], no "..". Default map.
map_basename: map
# Publish octomap_voxels and octomap_cloud (the voxel map itself is kept and saved either way). Default true.
publish_voxels: true
# Queue of each input and of the stamp synchronizer [messages]. Default 10.
queue_size: 10
# Local maps with more points are dropped before conversion. Default 2000000.
max_points: 2000000

# --- Occupancy grid (OccupancyMapperConfig) ---
# Cell edge [m]. Default 0.05.
resolution_m: 0.05
# The first grid spans [-h, h] x [-h, h] around the map origin; it grows as the robot goes beyond [m].
# Default 5.0.
initial_half_extent_m: 5.0
# The grid never grows beyond [-h, h] x [-h, h]; frames whose origin lies farther out than
# max_half_extent_m - max_range_m are skipped, so a wild registration cannot exhaust memory [m]. Default 200.
max_half_extent_m: 200.0
# Height band of obstacle points: below min_obstacle_height_m a point is floor (free space only), above
# max_obstacle_height_m it is ignored; min must be below max [m]. Defaults 0.05, 2.0.
min_obstacle_height_m: 0.05
max_obstacle_height_m: 2.0
# Planar range beyond which hits give free space only up to this range [m]. Default 3.0.
max_range_m: 3.0
# Points of one frame within this azimuth width (seen from the sensor origin) form one ray, one stripe
# plane; must stay below the stripe spacing (1.6 deg) [rad]. Default 0.007.
ray_width_rad: 0.007
# Neighbouring rays further apart in azimuth are not connected; a missing stripe is bridged [rad].
# Default 0.061 (3.5 deg).
max_ray_gap_rad: 0.061
# Neighbouring ray ends at most this far apart may be joined into one surface [m]. Default 0.5.
join_gap_m: 0.5
# A frame's points in a direction in which the map already holds an occupied cell nearer than this to the
# sensor are dropped: the triangulation sees nothing nearer than 0.4 m, and stripes on such a surface
# matched to wrong planes give points behind it [m]. 0 keeps all. Default 0.45.
blind_range_m: 0.45
# Joining needs the segment to make at least this angle with the farther ray; smaller angles are depth
# discontinuities that leave the shadow unseen (an occlusion boundary) [rad]. Default 0.17.
min_join_angle_rad: 0.17
# Occupancy probability fused per occupied / per free observation of a cell. One observation must decide
# a fresh cell: hit_probability >= occupied_threshold, miss_probability <= free_threshold.
# Defaults 0.7, 0.3.
hit_probability: 0.7
miss_probability: 0.3
# An observed cell is occupied at or above occupied_threshold, empty at or below free_threshold and, in
# between (conflicting evidence), occupied. Defaults 0.65, 0.35.
occupied_threshold: 0.65
free_threshold: 0.35

# --- Voxel map (VoxelMapperConfig, OctoMap OcTree with ray casting) ---
voxel:
  # Voxel edge [m]. Default 0.05.
  resolution_m: 0.05
  # Hits farther from their sensor origin give free rays up to this range only [m]. Default 3.0.
  max_range_m: 3.0
  # Occupancy probability fused per hit, in (0.5, 1), and per free pass, in (0, 0.5). Defaults 0.7, 0.4.
  probability_hit: 0.7
  probability_miss: 0.4
  # Occupancy probabilities are clamped to [min, max] so the map can change its mind. Defaults 0.1192, 0.971.
  clamping_min_probability: 0.1192
  clamping_max_probability: 0.971
  # A known voxel is occupied above this probability, else free. Default 0.5.
  occupancy_threshold: 0.5
  # Points and sensor origins farther than this from the map origin are skipped; must stay below
  # 32767 * resolution_m (OctoMap's key range) [m]. Default 1000.
  max_coordinate_m: 1000.0
