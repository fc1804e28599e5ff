# The hard corner of configs/suites/robustness.yaml, small enough for two cores
# (96 runs, about 5 minutes): the straight corridor and the left L on the sparse
# walls (posters, realistic) x both bodies x 3.85 / 3.0 m x centred / 0.9 m and
# 0.3 rad off, seeds 0-2. docs/robustness.md has its before/after table.
#
#   tauframe sweep configs/suites/sparse_walls.yaml --workers 2
description: "Issue 12: the sparse-wall corner of the robustness suite (posters, realistic; 3.0 m; off-centre start), 3 seeds"
base: ../navigate.yaml
set:
  platform.max_time_s: 90
worlds:
  corridor: {platform.world.kind: corridor}
  L_left: {platform.world.kind: L, platform.world.turn: left}
grid:
  platform.robot.model: [unicycle, skid_steer]
  platform.texture.kind: [posters, realistic]
  platform.world.width_m: [3.85, 3.0]
zip:
  platform.robot.start_offset_m: [0.0, 0.9]
  platform.robot.start_yaw_rad: [0.0, 0.3]
seeds: [0, 1, 2]
metrics: [success, collided, outcome, time_to_goal_s, centering_rms_m, min_wall_distance_m]
