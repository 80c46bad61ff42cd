# Fig. 15 (first case): the robot goes from the start to the goal in open space.
name: fig15-open-space
grid: {origin: [0.0, 0.0], size: [6.0, 4.0], cell: 0.5}
start: [0.0, 0.0]
goal: [6.0, 4.0]
robot: {radius: 0.15, margin: 0.05}
obstacles: []
