# Issue 10: the goal is boxed in until t = 6 s; the robot waits and retries, then drives in.
# (Kept with the tests: the examples folder holds scenarios that plan at t = 0.)
name: goal-opens
grid: {origin: [0.0, 0.0], size: [6.0, 4.0], cell: 0.5}
start: [0.0, 2.0]
goal: [5.0, 2.0]
robot:
  radius: 0.15
  margin: 0.05
  lidar: {range: 6.0, beams: 180, fov_deg: 360, rate_hz: 10}
obstacles:
  - {type: rectangle, min: [4.0, 1.0], max: [4.2, 3.0], vanish_at: 6.0}   # the door
  - {type: rectangle, min: [4.0, 3.0], max: [6.0, 3.2]}
  - {type: rectangle, min: [4.0, 0.8], max: [6.0, 1.0]}
