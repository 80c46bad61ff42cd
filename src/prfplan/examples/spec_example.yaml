# The scenario of SPEC section 3: every kind of obstacle, a hidden and a timed one.
name: two-obstacles-spec
grid:
  origin: [0.0, 0.0]
  size: [4.0, 3.0]
  cell: 1.0
start: [0.0, 0.0]
goal: [4.0, 3.0]
robot:
  radius: 0.15
  margin: 0.05
  track: 0.30
  wheel_radius: 0.05
  max_wheel_speed: 10.0
  max_wheel_accel: 20.0
  camera: {fov_deg: 60, range: 2.0}
obstacles:
  - {type: circle, center: [1.5, 1.5], radius: 0.3}
  - {type: rectangle, min: [2.2, 0.4], max: [2.8, 1.2]}
  - {type: polygon, points: [[0.5, 2.0], [1.0, 2.6], [0.2, 2.8]]}
  - {type: circle, center: [3.0, 2.0], radius: 0.2, hidden: true}
  - {type: rectangle, min: [1, 1], max: [2, 2], appear_at: 5.0, vanish_at: 20.0}
