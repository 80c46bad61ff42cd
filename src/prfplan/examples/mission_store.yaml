# The paper's introduction: repeated traversals between a store and a production cell.
# A hidden obstacle is found on the first traversal; the knowledge is kept afterwards.
name: store-production-mission
grid: {origin: [0.0, 0.0], size: [6.0, 4.0], cell: 0.25}
robot: {radius: 0.15, margin: 0.05, camera: {fov_deg: 70, range: 2.0}}
mission: {waypoints: [[0.0, 0.0], [6.0, 4.0]], repeat: 2}
obstacles:
  - {type: rectangle, min: [2.0, 0.5], max: [2.6, 1.5]}
  - {type: circle, center: [3.6, 2.6], radius: 0.4, hidden: true}
  - {type: rectangle, min: [4.0, 0.4], max: [4.6, 1.0], appear_at: 4.0, vanish_at: 30.0}
