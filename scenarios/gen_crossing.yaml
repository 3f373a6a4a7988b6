# Four streams of four robots in single file through one crossing point; opposing streams
# keep to their right (lane_offset), so the conflicts are at the crossing, not head-on.
name: gen_crossing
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
predictor: {kind: cpa, horizon: 2.0}
avoidance: {kind: priority}
