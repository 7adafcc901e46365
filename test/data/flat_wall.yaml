# A single long flat wall for range-accuracy and bad-input tests: its near face is the plane x = 1.45,
# 1.38 m ahead of the left camera at the start pose.
format: 1
name: flat_wall
wall_height: 2.5
walls:
  - points: [[1.5, -6.0], [1.5, 6.0]]
    thickness: 0.1
start: [0.0, 0.0, 0.0]
