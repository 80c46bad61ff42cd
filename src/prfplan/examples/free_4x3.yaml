# Fig. 6 / Fig. 15: the paper's [4x3] grid map, free environment.
name: free-4x3
grid:
  origin: [0.0, 0.0]
  size: [4.0, 3.0]
  cell: 1.0
start: [0.0, 0.0]
goal: [4.0, 3.0]
robot:
  radius: 0.15
  margin: 0.05
obstacles: []
