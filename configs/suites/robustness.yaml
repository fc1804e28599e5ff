# The robustness suite of issue 12: configs/navigate.yaml, unedited, over every world
# kind x robot body x wall texture x camera rate x corridor width x start pose,
# 20 seeds per cell. A sweep file. The single walls and the open box have no width
# (their worlds ignore width_m), so they run at one (exclude:): 10 worlds x 48 cells
# + 3 worlds x 24 cells = 552 runs per seed, 11040 for 20 seeds.
#
#   tauframe sweep configs/suites/robustness.yaml --workers 16     # -> runs/sweeps/robustness/
#   tauframe sweep configs/suites/robustness.yaml --dry-run        # list the runs
#   tauframe report runs/sweeps/robustness
#   tauframe sweep configs/suites/robustness.yaml --set seeds=3 --workers 2   # the quick form:
#       1656 runs, 1.5-2.5 hours on 2 cores; 89.8 % on 2026-12-24, 88.7 % of the
#       1385 runs reached on 2026-12-25, about 90.5 % with the Ts and the changes since
#       counted on the runs they alter; 1520/1656 = 91.8 % at the navigate.yaml of
#       2026-12-25 noon (the Ts swept apart), 1523/1656 = 92.0 % with
#       commit.free_level measured on the Ts (docs/robustness.md)
#
# Seeds 2000-2019 were never used while tuning (11-15 were; 1000-1009 measured the
# table in docs/robustness.md). The T branch is chosen by supervisor.commit.prefer,
# the goal's branch by platform.world.turn; both are set together per world below.
description: "Issue 12 robustness: navigate.yaml over worlds x robot x texture x fps x width x start pose, 20 seeds"
base: ../navigate.yaml
max_runs: 11040   # the whole suite: more than the default 10000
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
  platform.camera.fps: [15, 30]
  platform.world.width_m: [3.85, 3.0]
zip:
  platform.robot.start_offset_m: [0.0, 0.9]
  platform.robot.start_yaw_rad: [0.0, 0.3]
exclude:   # worlds without a width: the 3.0 m runs would repeat the 3.85 m ones exactly
  - {world: [single_wall_left, single_wall_right, open_box], platform.world.width_m: 3.0}
seeds: [2000, 2001, 2002, 2003, 2004, 2005, 2006, 2007, 2008, 2009,
        2010, 2011, 2012, 2013, 2014, 2015, 2016, 2017, 2018, 2019]
metrics: [success, collided, outcome, time_to_goal_s, centering_rms_m, min_wall_distance_m]
