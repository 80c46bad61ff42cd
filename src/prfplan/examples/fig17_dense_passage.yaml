# Fig. 17 (third case): dense obstacles form a belt across the whole box; the only way
# through is the one passage between two of them that is wide enough for the robot.
name: fig17-dense-passage
grid: {origin: [0.0, 0.0], size: [6.0, 5.0], cell: 0.25}
start: [0.0, 0.0]
goal: [6.0, 5.0]
robot: {radius: 0.15, margin: 0.05}
obstacles:
  - {type: circle, center: [0.12, 4.90], radius: 0.5}
  - {type: circle, center: [0.88, 4.26], radius: 0.5}
  - {type: circle, center: [1.65, 3.62], radius: 0.5}
  - {type: circle, center: [2.42, 2.98], radius: 0.5}
  - {type: circle, center: [3.76, 1.86], radius: 0.5}
  - {type: circle, center: [4.53, 1.22], radius: 0.5}
  - {type: circle, center: [5.30, 0.58], radius: 0.5}
  - {type: circle, center: [5.88, 0.10], radius: 0.5}
