# Fig. 16 (second case): a building with two obstacles and many passages to the goal;
# the robot goes from (1, 1) to (4, 3).
name: fig16-building
grid: {origin: [1.0, 1.0], size: [3.0, 2.0], cell: 0.25}
start: [1.0, 1.0]
goal: [4.0, 3.0]
robot: {radius: 0.12, margin: 0.03}
obstacles:
  - {type: rectangle, min: [1.6, 1.4], max: [2.3, 2.1]}
  - {type: rectangle, min: [2.85, 2.0], max: [3.5, 2.6]}
