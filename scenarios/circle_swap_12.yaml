# Twelve robots on a circle swap to the antipodal point: every pair meets near the centre.
name: circle_swap_12
seed: 0
world:
  bounds: [-6, -6, 6, 6]
  dt: 0.05
  duration: 25
robots:
  - {id: r01, position: [4.0, 0.0], heading: 180.0, speed: 1.0, radius: 0.25, priority: 0, goal: [-4.0, -0.0]}
  - {id: r02, position: [3.4641, 2.0], heading: 210.0, speed: 1.0, radius: 0.25, priority: 1, goal: [-3.4641, -2.0]}
  - {id: r03, position: [2.0, 3.4641], heading: 240.0, speed: 1.0, radius: 0.25, priority: 2, goal: [-2.0, -3.4641]}
  - {id: r04, position: [0.0, 4.0], heading: 270.0, speed: 1.0, radius: 0.25, priority: 0, goal: [-0.0, -4.0]}
  - {id: r05, position: [-2.0, 3.4641], heading: 300.0, speed: 1.0, radius: 0.25, priority: 1, goal: [2.0, -3.4641]}
  - {id: r06, position: [-3.4641, 2.0], heading: 330.0, speed: 1.0, radius: 0.25, priority: 2, goal: [3.4641, -2.0]}
  - {id: r07, position: [-4.0, 0.0], heading: 360.0, speed: 1.0, radius: 0.25, priority: 0, goal: [4.0, -0.0]}
  - {id: r08, position: [-3.4641, -2.0], heading: 390.0, speed: 1.0, radius: 0.25, priority: 1, goal: [3.4641, 2.0]}
  - {id: r09, position: [-2.0, -3.4641], heading: 420.0, speed: 1.0, radius: 0.25, priority: 2, goal: [2.0, 3.4641]}
  - {id: r10, position: [-0.0, -4.0], heading: 450.0, speed: 1.0, radius: 0.25, priority: 0, goal: [0.0, 4.0]}
  - {id: r11, position: [2.0, -3.4641], heading: 480.0, speed: 1.0, radius: 0.25, priority: 1, goal: [-2.0, 3.4641]}
  - {id: r12, position: [3.4641, -2.0], heading: 510.0, speed: 1.0, radius: 0.25, priority: 2, goal: [-3.4641, 2.0]}
predictor: {kind: cpa, horizon: 2.0}
avoidance: {kind: priority}
