# Fig. 11 / Fig. 14: a [4x3] environment with two obstacles (OB-PRF, then BC-PRF).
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
  - {type: circle, center: [1.0, 2.0], radius: 0.3}
  - {type: rectangle, min: [2.75, 0.7], max: [3.25, 1.3]}
