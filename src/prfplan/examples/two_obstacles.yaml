# Fig. 11 / Fig. 14 (Case 1): a [4x3] environment with two obstacles.  OB-PRF marks the
# nodes they occupy (after growing them by the robot radius + margin) as fault nodes and
# removes every path through them; V-PRF ranks the rest; BC-PRF draws the best one.
name: two-obstacles
grid:
  origin: [0.0, 0.0]
  size: [4.0, 3.0]
  cell: 1.0
start: [0.0, 0.0]
goal: [4.0, 3.0]
robot:
  radius: 0.15
  margin: 0.05
obstacles:
  - {type: circle, center: [2.0, 1.9], radius: 0.35}
  - {type: rectangle, min: [0.75, 0.6], max: [1.3, 1.25]}
