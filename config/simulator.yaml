# Simulator defaults (trinocular_nbv/simulator). The head geometry comes from robot_description
# (urdf/trinocular_robot.urdf); everything about image formation is here.

# Stereo pairs rendered per second of simulated time [Hz]. Default 5.
frame_rate_hz: 5.0
# Seed of the image noise. Default 1.
seed: 1
# Drive /clock from the simulation (needs /use_sim_time true). Default false.
publish_clock: false
# Simulated seconds per wall second when driving /clock; 0 runs as fast as rendering allows. Default 1.
real_time_factor: 1.0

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
