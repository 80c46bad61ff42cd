# Issue 10: a box patrols back and forth across a corridor (waypoints, loop).
name: patrol-corridor
grid: {origin: [0.0, 0.0], size: [8.0, 3.0], cell: 0.5}
start: [0.0, 1.5]
goal: [8.0, 1.5]
robot: {radius: 0.15, margin: 0.05}
obstacles:
  - {type: rectangle, min: [0.0, 2.6], max: [8.0, 3.0]}     # corridor walls
  - {type: rectangle, min: [0.0, 0.0], max: [8.0, 0.4]}
  - {type: rectangle, min: [3.8, 0.5], max: [4.2, 0.9],
     motion: {waypoints: [[3.8, 0.5], [3.8, 2.1]], speed: 0.3, loop: true}}
