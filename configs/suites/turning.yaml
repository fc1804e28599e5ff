# The turning worlds on every texture: the regression check for the corner direction
# (docs/robustness.md, "wrong-way corners").
#
#   tauframe sweep configs/suites/turning.yaml --workers 2
description: "Issue 12: the turning worlds (L either way, S, U, Z, T) x both bodies x three textures, 3.85 m, centred, 15 Hz, seeds 5000-5001: 72 runs"
base: ../navigate.yaml
set:
  platform.max_time_s: 90
worlds:
  L_left: {platform.world.kind: L, platform.world.turn: left}
  L_right: {platform.world.kind: L, platform.world.turn: right}
  S: {platform.world.kind: S}
  U: {platform.world.kind: U}
  Z: {platform.world.kind: Z}
  T_left: {platform.world.kind: T, platform.world.turn: left, supervisor.commit.prefer: left}
grid:
  platform.robot.model: [unicycle, skid_steer]
  platform.texture.kind: [bernoulli, posters, realistic]
seeds: [5000, 5001]
metrics: [success, collided, outcome, time_to_goal_s, centering_rms_m, min_wall_distance_m]
