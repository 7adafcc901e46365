# Cloud filter defaults (trinocular_nbv/cloud_filter). Steps run in this order; each can be switched off.

# Frame the cloud is transformed into (tf2). Default base_link.
target_frame: base_link
# Subscriber queue; older clouds are dropped when processing falls behind [messages]. Default 2.
queue_size: 2
# Longest wait for the cloud's transform; the cloud is dropped after it [s]. Default 0.1.
tf_timeout_s: 0.1
# Clouds with more points are refused before conversion. Default 2000000.
max_points: 2000000
# Subscribe to trinocular/points only while trinocular/points_filtered has subscribers. Default true.
lazy: true

# Height band in the target frame: keep min_height_m <= z <= max_height_m [m]. The floor is kept: the
# mappers take free space from it. Defaults on, -0.1, 2.0.
height_band_enabled: true
min_height_m: -0.1
max_height_m: 2.0
# Voxel grid: points of each voxel are replaced by their centroid [m]. Defaults on, 0.02.
voxel_enabled: true
voxel_leaf_m: 0.02
# Radius outlier removal: a point needs outlier_min_neighbours others within outlier_radius_m [m].
# Defaults on, 0.06, 2.
outlier_enabled: true
outlier_radius_m: 0.06
outlier_min_neighbours: 2
