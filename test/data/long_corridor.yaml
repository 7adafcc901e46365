# A long featureless corridor: two parallel walls 40 m long, 1.6 m apart, nothing else in sensor range.
# ICP can slide along it, so a registration here must be refused as unconstrained.
format: 1
name: long_corridor
wall_height: 2.4
walls:
  - points: [[-20.0, 0.8], [20.0, 0.8]]
    thickness: 0.1
  - points: [[-20.0, -0.8], [20.0, -0.8]]
    thickness: 0.1
start: [0.0, 0.0, 0.0]
