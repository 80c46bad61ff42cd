# Fig. 20 (sixth/seventh cases): circular obstacles, where a polygon-vertex method
# (traversability vectors) has no vertices to connect; PRF works with any shape.
name: fig20-circles
grid: {origin: [0.0, 0.0], size: [6.0, 4.0], cell: 0.25}
start: [0.0, 0.0]
goal: [6.0, 4.0]
robot: {radius: 0.15, margin: 0.05}
obstacles:
  - {type: circle, center: [1.5, 1.0], radius: 0.6}
  - {type: circle, center: [3.0, 2.4], radius: 0.7}
  - {type: circle, center: [4.7, 1.4], radius: 0.55}
  - {type: circle, center: [2.2, 3.2], radius: 0.4}
