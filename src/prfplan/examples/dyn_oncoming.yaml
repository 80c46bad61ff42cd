# Issue 10: an obstacle comes straight at the robot along its way; the robot steps aside.
name: oncoming
grid: {origin: [0.0, 0.0], size: [8.0, 4.0], cell: 0.5}
start: [0.0, 2.0]
goal: [8.0, 2.0]
robot: {radius: 0.15, margin: 0.05}
obstacles:
  - {type: circle, center: [9.0, 2.0], radius: 0.3, motion: {velocity: [-0.3, 0.0]}}
