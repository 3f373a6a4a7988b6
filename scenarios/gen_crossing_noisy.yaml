# gen_crossing seen through imperfect sensors: 5 cm position noise, 0.2 m/s velocity noise,
# 6 m range. The physics is the same; only what predictors and policies see changes. With it,
# `measure` shows misses and how velocities estimated from noisy positions fare.
name: gen_crossing_noisy
seed: 0
world:
  bounds: [-12, -12, 12, 12]
  dt: 0.05
  duration: 20
generate:
  kind: crossing
  streams: 4
  per_stream: 4
  spacing: 1.2
  distance: 3.0
  lane_offset: 0.4
  jitter: 0.3
  robot_radius: 0.2
  speed: 1.0
  speed_jitter: 0.15
sensing: {range: 6.0, position_noise: 0.05, velocity_noise: 0.2}
predictor: {kind: cpa, horizon: 2.0}
avoidance: {kind: priority}
