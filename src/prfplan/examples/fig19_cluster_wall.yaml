# Fig. 19 (fifth case): a row of obstacles with gaps narrower than the robot: a cluster
# that forms a wall; the robot goes round its end.
name: fig19-cluster-wall
grid: {origin: [0.0, 0.0], size: [6.0, 5.0], cell: 0.25}
start: [0.0, 0.0]
goal: [5.0, 5.0]
robot: {radius: 0.15, margin: 0.05}
obstacles:
  - {type: rectangle, min: [0.6, 2.3], max: [1.3, 2.8]}
  - {type: rectangle, min: [1.55, 2.3], max: [2.3, 2.8]}
  - {type: rectangle, min: [2.55, 2.3], max: [3.3, 2.8]}
  - {type: rectangle, min: [3.55, 2.3], max: [4.3, 2.8]}
  - {type: circle, center: [4.7, 2.55], radius: 0.3}
