# docs/kinematics.md: a six-robot swap on the unicycle drive
name: drive_unicycle
seed: 0
world:
  bounds: [-5, -5, 5, 5]
  dt: 0.1
  duration: 16.0
  drive: {model: unicycle, max_turn_rate: 90.0, max_accel: 1.0}
robots:
- id: r0
  position: [2.866, 0.887]
  heading: 257.2
  speed: 1.0
  radius: 0.3
  goal: [-2.866, -0.887]
  priority: 1
- id: r1
  position: [0.665, 2.925]
  heading: 317.2
  speed: 1.0
  radius: 0.3
  goal: [-0.665, -2.925]
  priority: 2
- id: r2
  position: [-2.201, 2.039]
  heading: 377.2
  speed: 1.0
  radius: 0.3
  goal: [2.201, -2.039]
  priority: 1
- id: r3
  position: [-2.866, -0.887]
  heading: 437.2
  speed: 1.0
  radius: 0.3
  goal: [2.866, 0.887]
  priority: 2
- id: r4
  position: [-0.665, -2.925]
  heading: 497.2
  speed: 1.0
  radius: 0.3
  goal: [0.665, 2.925]
  priority: 1
- id: r5
  position: [2.201, -2.039]
  heading: 557.2
  speed: 1.0
  radius: 0.3
  goal: [-2.201, 2.039]
  priority: 2
predictor: {kind: cpa, horizon: 3.0}
avoidance: {kind: priority_orca}
