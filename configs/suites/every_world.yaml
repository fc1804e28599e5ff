# Every world kind once per body, texture and corner of the suite, on one seed: the
# before/after check of docs/robustness.md (seed 6100 was never used while tuning).
#
#   tauframe sweep configs/suites/every_world.yaml --workers 2
#   tauframe sweep configs/suites/every_world.yaml --set "seeds=[6101]" --workers 2
description: "Issue 12: every world kind x body x texture, the easy (3.85 m, centred) and the hard (3.0 m, 0.9 m / 0.3 rad off) corner, 15 Hz, one seed: 156 runs"
base: ../navigate.yaml
set:
  platform.max_time_s: 90
worlds:
  corridor: {platform.world.kind: corridor}
  L_left: {platform.world.kind: L, platform.world.turn: left}
  L_right: {platform.world.kind: L, platform.world.turn: right}
  L_45: {platform.world.kind: L, platform.world.turn_deg: 45}
  L_135: {platform.world.kind: L, platform.world.turn_deg: 135}
  S: {platform.world.kind: S}
  U: {platform.world.kind: U}
  Z: {platform.world.kind: Z}
  single_wall_left: {platform.world.kind: single_wall, platform.world.wall_side: left}
  single_wall_right: {platform.world.kind: single_wall, platform.world.wall_side: right}
  open_box: {platform.world.kind: open_box}
  T_left: {platform.world.kind: T, platform.world.turn: left, supervisor.commit.prefer: left}
  T_right: {platform.world.kind: T, platform.world.turn: right, supervisor.commit.prefer: right}
grid:
  platform.robot.model: [unicycle, skid_steer]
  platform.texture.kind: [bernoulli, posters, realistic]
zip:
  platform.world.width_m: [3.85, 3.0]
  platform.robot.start_offset_m: [0.0, 0.9]
  platform.robot.start_yaw_rad: [0.0, 0.3]
seeds: [6100]
metrics: [success, collided, outcome, time_to_goal_s, centering_rms_m, min_wall_distance_m]
