# Two corridors 2 m wide meet at a right angle; the inside corner is a solid block, so the
# east-bound and the north-bound robot cannot see each other until each is about 2 m from the
# junction. Robots see through a 360-beam lidar; priority_orca plans only against what it
# tracks. The same file with `sensing: {}` sees through the block (docs/sensing.md).
name: blind_corner
seed: 0
world: {bounds: [-9, -9, 9, 9], dt: 0.1, duration: 18}
generate: {kind: blind_corner, per_arm: 1, width: 2.0, distance: 6.0, speed: 1.0, robot_radius: 0.25,
           max_accel: 2.0}
sensing: {model: lidar, beams: 360, fov: 360, range: 8.0, noise: 0.01, rate: 10}
predictor: {kind: cpa, horizon: 3.0}
avoidance: {kind: priority_orca}
