# Issue 10: a walker crosses the robot's way at x = 3 (a tracked moving obstacle).
# The robot predicts the walker's course, stops and lets it pass (or goes around).
name: crossing-walker
grid: {origin: [0.0, 0.0], size: [6.0, 4.0], cell: 0.5}
start: [0.0, 2.0]
goal: [6.0, 2.0]
robot: {radius: 0.15, margin: 0.05}
obstacles:
  - {type: circle, center: [3.0, -0.5], radius: 0.25, motion: {velocity: [0.0, 0.35]}}
  - {type: rectangle, min: [1.5, 3.0], max: [2.0, 3.5]}
