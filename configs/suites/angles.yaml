# Corner angles beyond the suite's 45/90/135 left: the held-out check of docs/robustness.md
# ("sharp corners").  tauframe sweep configs/suites/angles.yaml --workers 2
description: "Issue 12: L corners of 60, 90 (right), 120 and 135 degrees (either way) x bodies x textures x the easy and hard corner, seed 6102 (held out): 60 runs"
base: ../navigate.yaml
set:
  platform.max_time_s: 90
worlds:
  L_135: {platform.world.kind: L, platform.world.turn_deg: 135}
  L_120: {platform.world.kind: L, platform.world.turn_deg: 120}
  L_right_135: {platform.world.kind: L, platform.world.turn: right, platform.world.turn_deg: 135}
  L_60: {platform.world.kind: L, platform.world.turn_deg: 60}
  L_right: {platform.world.kind: L, platform.world.turn: right}
grid:
  platform.robot.model: [unicycle, skid_steer]
  platform.texture.kind: [bernoulli, posters, realistic]
zip:
  platform.world.width_m: [3.85, 3.0]
  platform.robot.start_offset_m: [0.0, 0.9]
  platform.robot.start_yaw_rad: [0.0, 0.3]
seeds: [6102]
metrics: [success, collided, outcome, time_to_goal_s]
