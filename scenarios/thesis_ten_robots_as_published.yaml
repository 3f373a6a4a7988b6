# The appendix MATLAB (Top.M, Lambda.M, Collision.M; Pancholi 2011) as printed, bugs included:
# h = 0.5 s (`h = .5`), 19 iterations (`for k=1:h:10`), R = 0.2 in the test (`R = .2`), only
# the five fixed pairs checked (Figure 8), the MATLAB's speeds, priorities and starting state.
# The MATLAB's axis limits (`axis ([-50 10 -10 50])`) frame an open world: Top.M has no walls.
# Judged by pymunk contacts; docs/thesis.md compares it with the fixed method
# (thesis_ten_robots.yaml) and measures each bug (tools/reproduce_thesis.py).
name: thesis_ten_robots_as_published
seed: 0
world:
  bounds: [-50, -10, 10, 50]
  boundary: open
  dt: 0.5
  duration: 10
robots:
  - {id: r1, position: [0, 3], heading: -90, speed: 1.0, radius: 0.2, priority: 10}
  - {id: r2, position: [3, 0], heading: -180, speed: 1.2, radius: 0.2, priority: 1}
  - {id: r3, position: [-45, 45], heading: -90, speed: 1.0, radius: 0.2, priority: 11}
  - {id: r4, position: [-40, 40], heading: -180, speed: 1.2, radius: 0.2, priority: 1}
  - {id: r5, position: [-35, 35], heading: -90, speed: 1.0, radius: 0.2, priority: 1}
  - {id: r6, position: [-30, 30], heading: -180, speed: 1.2, radius: 0.2, priority: 11}
  - {id: r7, position: [-25, 25], heading: -90, speed: 1.0, radius: 0.2, priority: 1}
  - {id: r8, position: [-20, 20], heading: -180, speed: 1.2, radius: 0.2, priority: 1}
  - {id: r9, position: [-15, 15], heading: -90, speed: 1.0, radius: 0.2, priority: 10}
  - {id: r10, position: [-10, 10], heading: -180, speed: 1.2, radius: 0.2, priority: 1}
predictor:
  kind: los
  variant: thesis
  pairs: [[r1, r2], [r3, r4], [r5, r6], [r7, r8], [r9, r10]]
avoidance: {kind: priority, variant: thesis}
