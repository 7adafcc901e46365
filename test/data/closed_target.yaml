# simple_room's walls with the target E inside a closed box room (no door): the target can never be
# reached, so target-mode exploration must end by itself with a reason (exploration_unreachable_target.test).
format: 1
name: closed_target
wall_height: 2.0
walls:
  - points: [[0.0, 0.0], [6.0, 0.0], [6.0, 5.0], [0.0, 5.0], [0.0, 0.0]]
    thickness: 0.1
  - points: [[4.0, 3.0], [5.5, 3.0], [5.5, 4.5], [4.0, 4.5], [4.0, 3.0]]
    thickness: 0.1
obstacles:
  - points: [[1.5, 1.2], [2.7, 1.2], [2.7, 1.9], [1.5, 1.9]]
    height: 0.8
start: [0.7, 0.6, 0.785]
target: [4.75, 3.75]
