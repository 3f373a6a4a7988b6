# Sixteen robots generated on a circle, each bound for the antipodal point (issue 3 generator).
# Jitter and speed spread come from the seed, so `measure --seeds N` sees N different swaps.
name: gen_circle_swap
seed: 0
world:
  bounds: [-7, -7, 7, 7]
  dt: 0.05
  duration: 16
generate:
  kind: circle_swap
  count: 16
  radius: 5.0
  robot_radius: 0.25
  speed: 1.0
  speed_jitter: 0.2
  jitter: 0.3
  priority: index
predictor: {kind: cpa, horizon: 2.0}
avoidance: {kind: priority}
