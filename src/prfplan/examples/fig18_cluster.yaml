# Fig. 18 (fourth case): obstacles too close together to pass between; PRF treats them as
# one cluster (their grown shapes merge, the nodes between them are faults) and goes round.
name: fig18-cluster
grid: {origin: [0.0, 0.0], size: [6.0, 4.0], cell: 0.25}
start: [0.0, 0.0]
goal: [6.0, 4.0]
robot: {radius: 0.15, margin: 0.05}
obstacles:
  - {type: circle, center: [2.4, 1.6], radius: 0.35}
  - {type: circle, center: [3.05, 1.95], radius: 0.3}
  - {type: circle, center: [2.7, 2.55], radius: 0.3}
  - {type: circle, center: [3.5, 2.6], radius: 0.3}
  - {type: rectangle, min: [3.3, 1.2], max: [3.9, 1.7]}
