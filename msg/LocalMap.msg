# One local map: the clouds of one sweep of the head at a standstill, assembled in the local frame
# (the base frame at the capture pose), with the sensor origin of every view so that mappers can ray
# cast free space from it.

# stamp: time of the capture pose; frame_id: the frame of `pose` (the odom frame)
Header header
# The base pose at capture in header.frame_id: the odometry's estimate of the local frame
geometry_msgs/Pose pose
# The points in the local frame, x y z (float32), view after view; cloud.header.frame_id is the base
# frame and cloud.header.stamp equals header.stamp (the robot stood still)
sensor_msgs/PointCloud2 cloud
# Index of the first point of each view in cloud; non-decreasing, one per view
uint32[] view_offsets
# Sensor origin of each view in the local frame [m]
geometry_msgs/Point[] view_origins
