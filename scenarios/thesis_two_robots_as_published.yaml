# The thesis's Figure 12 as the appendix MATLAB computes it: Top.M's robots 1 and 2 (its
# figure(2)), h = 0.5 s, R = 0.2, the MATLAB's test and avoidance as printed, bugs included.
# The figure's axis limits [-3 3 -3 3] (widened by half a metre so robot 1 starts inside)
# frame an open world: Top.M has no walls.
name: thesis_two_robots_as_published
seed: 0
world:
  bounds: [-3.5, -3.5, 3.5, 3.5]
  boundary: open
  dt: 0.5
  duration: 10
robots:
  - {id: r1, position: [0, 3], heading: -90, speed: 1.0, radius: 0.2, priority: 10}
  - {id: r2, position: [3, 0], heading: -180, speed: 1.2, radius: 0.2, priority: 1}
predictor:
  kind: los
  variant: thesis
  pairs: [[r1, r2]]
avoidance: {kind: priority, variant: thesis}
