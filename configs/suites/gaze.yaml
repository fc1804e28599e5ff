# The active-camera ablation of issue 15 (docs/gaze.md): how rotation is kept out of
# the flow, in the straight corridor, the L and the S, both robot bodies, 20 seeds
# (4 variants x 3 worlds x 2 bodies x 20 seeds = 480 runs). A sweep file.
#
#   tauframe sweep configs/suites/gaze.yaml --workers 16             # -> runs/sweeps/gaze/
#   tauframe sweep configs/suites/gaze.yaml --set seeds=3 --workers 2   # the reduced form
#   tauframe report runs/sweeps/gaze
#
# Every variant runs configs/navigate.yaml's pipeline, laws and supervisor (the
# base, navigate_gaze.yaml, is navigate.yaml with the pan joint, the gaze and spread
# steering). sense_act: configs/navigate.yaml itself (fixed camera, sense/act
# 0.4 / 0.25 s, straight while sensing; its tau derotates what rotation an act
# phase leaves in the next window). The three that steer continuously share
# navigate_gaze.yaml's spread steering (commits at full u) and windowed decisions,
# so they differ only in how the rotation is removed: derotation: fixed camera,
# software derotation with the platform's omega; active: the camera stabilised by
# the pan joint, no derotation; active_derot: the same plus derotation of what
# rotation is left (a skid-steer body's gyro-led camera is a frame late):
# navigate_gaze.yaml as shipped. The per-frame form of the first passes
# (active_frame) ran corridor_L.yaml's supervisor: this file at 7cf9e3a.
description: "Issue 15: sense/act vs software derotation vs active camera vs active camera + derotation (spread steering, navigate.yaml's supervisor); straight / L / S, unicycle and skid-steer, 20 seeds"
base: ../navigate_gaze.yaml
set:
  platform.max_time_s: 90
worlds:
  corridor: {platform.world.kind: corridor}
  L: {platform.world.kind: L}
  S: {platform.world.kind: S}
variants:
  sense_act:
    supervisor.sense_act: {enabled: true, sense_s: 0.4, act_s: 0.25, discard: 0.25, act_until: heading,
                           max_act_s: 1.5, statistic: median, min_fraction: 0.5}
    gaze.enabled: false
    platform.camera.pan.enabled: false
    tau: {type: radial, form: midpoint, derotate: true}
  derotation:
    gaze.enabled: false
    platform.camera.pan.enabled: false
    tau.derotate: true
  active: {tau.derotate: false}
  active_derot: {}
# the body's yaw rate for the gaze matched to the body: the kinematic unicycle turns
# exactly at the commanded u (a gyro is a frame late); a skid-steer body answers u
# over several frames, so only its gyro says what it did (docs/gaze.md)
zip:
  platform.robot.model: [unicycle, skid_steer]
  gaze.source: [command, motion]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
metrics: [success, time_to_goal_s, centering_rms_m, tau_err_l_turning, tau_err_r_turning, tau_err_fl_turning,
          tau_err_l_sensed_turning, tau_err_r_sensed_turning, tau_err_fl_sensed_turning]
