# The off-centre start in the narrow width, where most of the suite fails
# (docs/robustness.md, "wrong-way corners").
#
#   tauframe sweep configs/suites/offcentre.yaml --workers 2
description: "Issue 12: a start 0.9 m off centre, yawed 0.3 rad at the wall, in a 3.0 m corridor and L, both bodies, three textures, seeds 5100-5103: 48 runs"
base: ../navigate.yaml
set:
  platform.max_time_s: 90
  platform.world.width_m: 3.0
  platform.robot.start_offset_m: 0.9
  platform.robot.start_yaw_rad: 0.3
worlds:
  corridor: {platform.world.kind: corridor}
  L_left: {platform.world.kind: L, platform.world.turn: left}
grid:
  platform.robot.model: [unicycle, skid_steer]
  platform.texture.kind: [bernoulli, posters, realistic]
seeds: [5100, 5101, 5102, 5103]
metrics: [success, collided, outcome, time_to_goal_s, centering_rms_m, min_wall_distance_m]
