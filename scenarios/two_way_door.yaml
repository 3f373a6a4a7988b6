# Two rooms 6 m square side by side, one door 1 m wide (two robot diameters) in the wall
# between them, six robots in each room bound for goals in the other: the two flows must take
# turns in the door. Priorities 1 and 2 alternate. `generate: {kind: door}` spreads starts and
# goals over each room, never in the doorway, anew for every seed (`run --seed N`).
name: two_way_door
seed: 0
world: {bounds: [-7, -4, 7, 4], dt: 0.1, duration: 40}
generate:
  kind: door
  per_side: 6
  door_width: 1.0
  room_length: 6.0
  room_width: 6.0
  robot_radius: 0.25
  speed: 1.0
  priority: levels
  levels: 2
predictor: {kind: cpa, horizon: 3.0}
avoidance: {kind: priority_orca}
