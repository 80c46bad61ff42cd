# Issue 10: two robots swap ends of a room; each plans with PRF, senses the other with its
# lidar and treats it as a moving obstacle.
name: swap-ends
grid: {origin: [0.0, 0.0], size: [6.0, 3.0], cell: 0.5}
seed: 1
robots:
  - name: r1
    start: [0.0, 1.5]
    goal: [6.0, 1.5]
    robot: {radius: 0.15, margin: 0.05, lidar: {range: 3.0, beams: 180, rate_hz: 10}}
  - name: r2
    start: [6.0, 1.5]
    goal: [0.0, 1.5]
    robot: {radius: 0.15, margin: 0.05, lidar: {range: 3.0, beams: 180, rate_hz: 10}}
obstacles:
  - {type: circle, center: [3.0, 0.3], radius: 0.3}
