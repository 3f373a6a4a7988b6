# Two robots crossing at right angles, judged by the example package's plug-ins.
name: crossing_tau
world: {bounds: [-6, -6, 6, 6], dt: 0.1, duration: 10}
robots:
  - {id: east, position: [-4, 0], heading: 0, speed: 1.0, radius: 0.3, priority: 2, goal: [4, 0]}
  - {id: north, position: [0, -4], heading: 90, speed: 1.0, radius: 0.3, priority: 1, goal: [0, 4]}
predictor: {kind: tau, horizon: 3.0}
avoidance: {kind: yield_by_rank}
