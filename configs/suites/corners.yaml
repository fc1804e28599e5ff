# Every turning and single-wall world of configs/suites/robustness.yaml on the default
# walls (bernoulli, 15 Hz, 3.85 m, centred start), both bodies, seeds 0-2: 60 runs,
# a few minutes on two cores; the regression check for supervisor changes.
#
#   tauframe sweep configs/suites/corners.yaml --workers 2
description: "Issue 12: every turning and single-wall world on the default walls, both bodies, 3 seeds"
base: ../navigate.yaml
set:
  platform.max_time_s: 90
worlds:
  L_right: {platform.world.kind: L, platform.world.turn: right}
  L_45: {platform.world.kind: L, platform.world.turn_deg: 45}
  L_135: {platform.world.kind: L, platform.world.turn_deg: 135}
  S: {platform.world.kind: S}
  U: {platform.world.kind: U}
  Z: {platform.world.kind: Z}
  single_wall_left: {platform.world.kind: single_wall, platform.world.wall_side: left}
  single_wall_right: {platform.world.kind: single_wall, platform.world.wall_side: right}
  T_left: {platform.world.kind: T, platform.world.turn: left, supervisor.commit.prefer: left}
  T_right: {platform.world.kind: T, platform.world.turn: right, supervisor.commit.prefer: right}
grid:
  platform.robot.model: [unicycle, skid_steer]
seeds: [0, 1, 2]
metrics: [success, collided, outcome, time_to_goal_s, centering_rms_m, min_wall_distance_m]
