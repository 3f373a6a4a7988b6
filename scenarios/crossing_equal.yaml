# A right-angle crossing at equal priority, with a non-cooperative obstacle drifting through.
name: crossing_equal
seed: 0
world: {bounds: [-8, -8, 8, 8], dt: 0.1, duration: 15, contact: physical}
robots:
  - {id: east, position: [-5, 0], heading: 0, speed: 1.0, radius: 0.3, goal: [6, 0]}
  - {id: north, position: [0, -5], heading: 90, speed: 1.0, radius: 0.3, goal: [0, 6]}
obstacles:
  - {id: drifter, position: [6, 6], heading: -135, speed: 0.4, radius: 0.5, turn_rate: 2}
predictor: {kind: los, horizon: 3.0}
avoidance: {kind: priority}
