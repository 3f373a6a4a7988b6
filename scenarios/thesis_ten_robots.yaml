# The appendix's ten robots (Top.M): five crossing pairs, speeds 1.0 / 1.2, the MATLAB's
# priorities. Unlike the MATLAB, every robot is checked against every other (Figure 9),
# not only against its fixed partner, and robot 5 keeps its own heading.
name: thesis_ten_robots
seed: 0
world:
  bounds: [-50, -12, 12, 50]
  dt: 0.1
  duration: 12
robots:
  - {id: r1, position: [0, 3], heading: -90, speed: 1.0, radius: 0.2, priority: 10}
  - {id: r2, position: [3, 0], heading: 180, speed: 1.2, radius: 0.2, priority: 1}
  - {id: r3, position: [-45, 45], heading: -90, speed: 1.0, radius: 0.2, priority: 11}
  - {id: r4, position: [-40, 40], heading: 180, speed: 1.2, radius: 0.2, priority: 1}
  - {id: r5, position: [-35, 35], heading: -90, speed: 1.0, radius: 0.2, priority: 1}
  - {id: r6, position: [-30, 30], heading: 180, speed: 1.2, radius: 0.2, priority: 11}
  - {id: r7, position: [-25, 25], heading: -90, speed: 1.0, radius: 0.2, priority: 1}
  - {id: r8, position: [-20, 20], heading: 180, speed: 1.2, radius: 0.2, priority: 1}
  - {id: r9, position: [-15, 15], heading: -90, speed: 1.0, radius: 0.2, priority: 10}
  - {id: r10, position: [-10, 10], heading: 180, speed: 1.2, radius: 0.2, priority: 1}
predictor: {kind: los, horizon: 3.0}
avoidance: {kind: priority}
