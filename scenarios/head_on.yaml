# Two robots of equal priority head-on: the thesis's rule 3 (the lower id turns).
name: head_on
world: {bounds: [-6, -3, 6, 3], dt: 0.1, duration: 12}
robots:
  - {id: a, position: [-4, 0], heading: 0, speed: 1.0, radius: 0.3, goal: [4, 0]}
  - {id: b, position: [4, 0], heading: 180, speed: 1.0, radius: 0.3, goal: [-4, 0]}
predictor: {kind: cpa, horizon: 3.0}
avoidance: {kind: priority, turn_angle: 30}
