# Stripe triangulation defaults (trinocular_nbv/stripe_triangulation).

# Synchronize left/right images and camera_info by approximate instead of exact stamps. Default false.
approximate_sync: false
# Subscriber and synchronizer queue per input [messages]. Default 5.
queue_size: 5
# Largest left/right stamp difference accepted (with approximate_sync) [s]. Default 0.005.
max_pair_offset_s: 0.005
# A pair whose image has more saturated pixels than this fraction is dropped. Default 0.5.
max_saturated_fraction: 0.5
# Subscribe to the images only while trinocular/points has subscribers. Default true.
lazy: true

# Detection. Smallest stripe peak height above the local background [grey levels]. Default 14
# (the simulated ambient texture alone makes peaks of about 10).
min_amplitude_grey: 14.0
# The sub-pixel fit uses 2 * half_window_px + 1 samples around each peak [px]. Default 4.
half_window_px: 4
# Accepted range of the fitted Gaussian sigma [px]. Defaults 0.4 and 3.5.
min_width_px: 0.4
max_width_px: 3.5
# Noise model weighting the fit: read noise sigma [grey levels] and speckle fraction. Defaults 2 and 0.1.
read_noise_grey: 2.0
speckle_fraction: 0.10
# Samples at or above this grey level are left out of the fit (8-bit scale). Default 255.
saturation_grey: 255

# Matching. Largest distance of p3 (the point where the epipolar lines of p1 and p2 meet in the
# projector image) from its stripe [projector px]. Default 0.3: at least 3.6 sigma of the p3 noise out to
# 3 m (default sensor noise, normal incidence), and tight enough that few wrong pairs pass, so fewer left
# peaks are dropped as ambiguous.
stripe_tolerance_px: 0.3
# Largest row difference of the undistorted peaks of a pair (raw distorted input) [px]. Default 0.5.
row_tolerance_px: 0.5
# Working range: depths outside are dropped [m]. Defaults 0.4 and 3.0.
min_range_m: 0.4
max_range_m: 3.0
# Depths searched for pairs, at least the working range [m]. A surface outside the working range still
# claims its peaks: its pairs make a wrong stripe's pair at a depth inside the range ambiguous, instead of
# leaving that pair as the peak's only candidate. Searched within the working range only, a wall at 2.9 m gave
# about 50 points up to 2.5 m in front of it, and a wall 0.3 m ahead gave 1000 of its 1261 points up to 1.7 m
# behind it (rays through it clear free space inside obstacles). Searching to 20 m costs next to no true points
# (none at 1 m, 5 % at 0.45 m). Searching from 0.25 m removes the near ones too, but makes 10-25 % of the points of
# surfaces at 0.7-2.1 m ambiguous (a wrong near stripe family passes the tests), so it is off by default: lower
# match_min_range_m for a robot that works close to walls. match_min_range_m in (0, min_range_m],
# match_max_range_m at least max_range_m. Unset (as here), they are min_range_m and the larger of 20.0 and
# max_range_m.
# For a robot working close to walls, for example:
# match_min_range_m: 0.25
# match_max_range_m: 20.0
# Stripe continuity: a passing pair is kept only when a passing pair of another left peak, at most this
# many rectified rows above or below, has the same stripe at a similar column and depth; coincidental
# wrong matches are isolated, true ones continue the stripe curve [rows]. 0 turns the check off. Default 2.
continuity_rows: 2
# Largest left image column difference of a supporting pair [px]. Default 2.0.
continuity_column_px: 2.0
# Largest depth difference of a supporting pair, as a fraction of the pair's depth. Default 0.03.
continuity_depth_fraction: 0.03
# Surface check: a point is kept only when the point beside it in the left image (nearest left or right,
# in its row or the next) lit by the adjacent stripe lies within this fraction of its depth. Wrong pairs
# forming a continuous stripe of their own lie at another stripe plane's depth and fail it (0.2 passes
# adjacent stripes on a surface at up to 80 deg incidence). In the simulated office such pairs are 0.05 to
# 0.14 % of the points, and the check removes them all, but it also drops surfaces lit by one stripe only,
# door jambs seen from a few metres, which localization in a corridor depends on. 0 turns it off. Default 0.
neighbour_depth_fraction: 0.0
