# The single walls, both sides, on the skid-steer body: three textures x 15/30 Hz x
# two start poses (centred; 0.9 m towards the wall and yawed 0.3 rad at it). The
# development set of docs/robustness.md's "single walls on the responsive body"
# (seeds 7000-7001 were used to choose navigate.yaml's single-wall gain: measure
# elsewhere).
#
#   tauframe sweep configs/suites/single_walls.yaml --workers 2
#   tauframe sweep configs/suites/single_walls.yaml --set platform.robot.model=unicycle
description: "single walls, both sides, skid-steer, 3 textures x 2 rates x 2 starts: 24 runs per seed"
base: ../navigate.yaml
set:
  platform.max_time_s: 90
  platform.robot.model: skid_steer
  platform.world.width_m: 3.85   # no effect on a single wall: one value, no duplicate runs
worlds:
  single_wall_left: {platform.world.kind: single_wall, platform.world.wall_side: left}
  single_wall_right: {platform.world.kind: single_wall, platform.world.wall_side: right}
grid:
  platform.texture.kind: [bernoulli, posters, realistic]
  platform.camera.fps: [15, 30]
zip:
  platform.robot.start_offset_m: [0.0, 0.9]
  platform.robot.start_yaw_rad: [0.0, 0.3]
seeds: [7000, 7001]
metrics: [success, collided, outcome, time_to_goal_s, centering_rms_m, min_wall_distance_m]
