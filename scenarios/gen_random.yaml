# Thirty robots at random starts with random headings, speeds and goals (seeded, no overlaps).
name: gen_random
seed: 0
world:
  bounds: [-8, -8, 8, 8]
  dt: 0.05
  duration: 20
generate:
  kind: random
  count: 30
  robot_radius: 0.2
  speed_range: [0.6, 1.4]
  margin: 0.3
  priority: random
predictor: {kind: cpa, horizon: 2.0}
avoidance: {kind: priority}
