# A single long flat wall for range-accuracy tests: its near face is the plane x = 4.95.
format: 1
name: flat_wall
wall_height: 2.5
walls:
  - points: [[5.0, -6.0], [5.0, 6.0]]
    thickness: 0.1
start: [0.0, 0.0, 0.0]
