# The thesis's Figure 12 (Pancholi 2011): two robots cross at right angles.
# Without avoidance they touch near t = 2.63 s (closest approach 0.384 m < 0.4 m);
# with priority avoidance robot 2 (priority 1) slows and robot 1 passes first.
name: thesis_two_robots
seed: 0
world:
  bounds: [-6, -6, 6, 6]
  dt: 0.1
  duration: 8
  contact: physical
robots:
  - {id: r1, position: [0, 3], heading: -90, speed: 1.0, radius: 0.2, priority: 10}
  - {id: r2, position: [3, 0], heading: 180, speed: 1.2, radius: 0.2, priority: 1}
predictor: {kind: los, horizon: 3.0}
avoidance: {kind: priority}
