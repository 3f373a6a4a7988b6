# Opposing flows of eight robots in a 3 m wide corridor (the bounds are its walls), two lanes
# each, lanes shared: every robot meets oncoming ones head-on unless something gives way.
name: gen_corridor
seed: 0
world:
  bounds: [-10, -1.5, 10, 1.5]
  dt: 0.05
  duration: 25
generate:
  kind: corridor
  per_side: 8
  lanes: 2
  spacing: 1.2
  margin: 0.5
  jitter: 0.1
  robot_radius: 0.2
  speed: 1.0
  speed_jitter: 0.1
predictor: {kind: cpa, horizon: 2.0}
avoidance: {kind: priority}
