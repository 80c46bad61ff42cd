# A hidden obstacle (unknown to the map) sits on the planned path: the ahead camera finds
# it, the robot replans from where it stands and reaches the goal.
name: hidden-obstacle
grid: {origin: [0.0, 0.0], size: [6.0, 4.0], cell: 0.25}
start: [0.0, 0.0]
goal: [6.0, 4.0]
robot: {radius: 0.15, margin: 0.05, camera: {fov_deg: 60, range: 2.0}}
obstacles:
  - {type: rectangle, min: [1.0, 2.6], max: [1.8, 3.4]}
  - {type: circle, center: [3.0, 2.0], radius: 0.45, hidden: true}
