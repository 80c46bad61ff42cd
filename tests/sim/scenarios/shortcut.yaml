# A door in a wall vanishes at t = 2 s while the robot drives round by the gap at the
# bottom; it sees the door gone and takes the much shorter way through it.
name: shortcut
grid: {origin: [0.0, 0.0], size: [6.0, 4.0], cell: 0.5}
start: [0.0, 3.0]
goal: [6.0, 3.0]
robot:
  radius: 0.15
  margin: 0.05
  lidar: {range: 4.0, beams: 180, fov_deg: 360, rate_hz: 10}
obstacles:
  - {type: rectangle, min: [2.8, 1.0], max: [3.2, 4.0], vanish_at: 2.0}   # the door
  - {type: rectangle, min: [2.8, 0.5], max: [3.2, 1.0]}
