# Calibration of a stripe projector modelled as a third pinhole camera, published latched next to
# the stereo pair's camera_info. A message rather than a YAML file so that it travels with the images
# in a rosbag and reaches every consumer the same way camera_info does.
#
# header.frame_id is the projector's optical frame; the calibration itself is relative to the left
# camera's rectified optical frame, like the right camera's P in a stereo camera_info.
Header header

# Size of the projector's virtual image [px].
uint32 width
uint32 height

# 3x4 row-major projection of homogeneous points in the left rectified optical frame to projector
# pixels: P = K_projector [R | t].
float64[12] P

# Centre column of each stripe in the projector image, strictly ascending [px]. Stripe k is the light
# plane through the projector centre and the image line u = stripe_columns[k].
float64[] stripe_columns
