# Issue 10: no camera, a 360-degree lidar finds hidden obstacles (beside and in the way).
name: lidar-hidden
grid: {origin: [0.0, 0.0], size: [6.0, 4.0], cell: 0.5}
start: [0.0, 2.0]
goal: [6.0, 2.0]
seed: 7
robot:
  radius: 0.15
  margin: 0.05
  camera: null
  lidar: {range: 3.0, beams: 360, fov_deg: 360, rate_hz: 10, noise_std: 0.01}
obstacles:
  - {type: rectangle, min: [2.6, 1.4], max: [3.2, 2.6], hidden: true}
  - {type: circle, center: [1.5, 1.2], radius: 0.25, hidden: true}
  - {type: circle, center: [4.5, 2.9], radius: 0.3, hidden: true,
     motion: {velocity: [0.0, -0.15]}}
