# Twelve carts going round circles of 2 m (turn_rate = speed / radius) whose paths cross, and
# five robots crossing the field; ghost contacts, so every body keeps its path after a touch.
# `collision-course measure docs/kinematics/curved_paths.yaml --predictors cpa,ctrv --seeds 5`
name: curved_paths
seed: 0
world:
  bounds: [-9, -7, 9, 7]
  dt: 0.1
  duration: 30.0
  contact: ghost
  boundary: open
robots:
- id: r0
  position: [-7.5, -5.0]
  heading: 0
  speed: 0.8
  radius: 0.25
  goal: [7.5, -5.0]
- id: r1
  position: [-7.5, -2.5]
  heading: 0
  speed: 0.8
  radius: 0.25
  goal: [7.5, -2.5]
- id: r2
  position: [-7.5, 0.0]
  heading: 0
  speed: 0.8
  radius: 0.25
  goal: [7.5, 0.0]
- id: r3
  position: [-7.5, 2.5]
  heading: 0
  speed: 0.8
  radius: 0.25
  goal: [7.5, 2.5]
- id: r4
  position: [-7.5, 5.0]
  heading: 0
  speed: 0.8
  radius: 0.25
  goal: [7.5, 5.0]
obstacles:
- id: cart0
  position: [-2.0, -2.0]
  heading: 90.0
  speed: 1.0
  radius: 0.3
  turn_rate: 28.648
- id: cart1
  position: [-5.597, -3.204]
  heading: 127.0
  speed: 1.0
  radius: 0.3
  turn_rate: -28.648
- id: cart2
  position: [-3.449, 3.923]
  heading: 164.0
  speed: 1.0
  radius: 0.3
  turn_rate: 28.648
- id: cart3
  position: [-3.283, 0.133]
  heading: 201.0
  speed: 1.0
  radius: 0.3
  turn_rate: -28.648
- id: cart4
  position: [-1.696, -0.94]
  heading: 238.0
  speed: 1.0
  radius: 0.3
  turn_rate: 28.648
- id: cart5
  position: [1.992, -1.826]
  heading: 275.0
  speed: 1.0
  radius: 0.3
  turn_rate: -28.648
- id: cart6
  position: [-1.486, 0.662]
  heading: 312.0
  speed: 1.0
  radius: 0.3
  turn_rate: 28.648
- id: cart7
  position: [0.382, 3.963]
  heading: 349.0
  speed: 1.0
  radius: 0.3
  turn_rate: -28.648
- id: cart8
  position: [4.877, -3.798]
  heading: 386.0
  speed: 1.0
  radius: 0.3
  turn_rate: 28.648
- id: cart9
  position: [2.218, -1.092]
  heading: 423.0
  speed: 1.0
  radius: 0.3
  turn_rate: -28.648
- id: cart10
  position: [5.97, 2.347]
  heading: 460.0
  speed: 1.0
  radius: 0.3
  turn_rate: 28.648
- id: cart11
  position: [2.636, 0.537]
  heading: 497.0
  speed: 1.0
  radius: 0.3
  turn_rate: -28.648
predictor: {kind: ctrv, horizon: 3.0}
avoidance: {kind: none}
