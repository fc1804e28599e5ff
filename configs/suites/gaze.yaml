# The active-camera ablation of issue 15 (docs/gaze.md): how rotation is kept out of
# the flow, in the straight corridor, the L and the S, both robot bodies, 20 seeds
# (5 variants x 3 worlds x 2 bodies x 20 seeds = 600 runs). A sweep file.
#
#   tauframe sweep configs/suites/gaze.yaml --workers 16             # -> runs/sweeps/gaze/
#   tauframe sweep configs/suites/gaze.yaml --set seeds=3 --workers 2   # the reduced form
#   tauframe report runs/sweeps/gaze
#
# sense_act: the paper's way (fixed camera, sense/act 0.4 / 0.25 s: straight while
# sensing, no derotation). The three that steer continuously share
# navigate_gaze.yaml's spread steering and windowed decisions, so they differ only
# in how the rotation is removed: derotation: fixed camera, software derotation with
# the platform's omega; active: the camera stabilised by the pan joint, no
# derotation; active_derot: the same plus derotation of what rotation is left (a
# skid-steer body's gyro-led camera is a frame late): navigate_gaze.yaml as shipped.
# active_frame: the first form of navigate_gaze.yaml (per-frame continuous
# decisions on a 0.4 s median, gains x 0.385, the camera led back by follow_k).
description: "Issue 15: sense/act vs software derotation vs active camera vs active camera + derotation (spread steering), and the per-frame active form; straight / L / S, unicycle and skid-steer, 20 seeds"
base: ../navigate_gaze.yaml
set:
  platform.max_time_s: 90
worlds:
  corridor: {platform.world.kind: corridor}
  L: {platform.world.kind: L}
  S: {platform.world.kind: S}
variants:
  sense_act:
    supervisor.sense_act: {enabled: true, sense_s: 0.4, act_s: 0.25, discard: 0.25}
    gaze.enabled: false
    platform.camera.pan.enabled: false
    tau: {type: radial, form: midpoint, derotate: false}
  derotation:
    gaze.enabled: false
    platform.camera.pan.enabled: false
    tau.derotate: true
  active: {tau.derotate: false}
  active_derot: {}
  active_frame:
    supervisor.sense_act: {enabled: false, window_s: 0.4, min_fraction: 0.5}
    gaze: {enabled: true, source: motion, range_rad: 0.9, recentre_rate_rad_s: 1.5, settle_s: 0.5,
           handling: discard, turn_camera: stabilise}
    tau: {type: radial, form: midpoint, derotate: false, centre: foe, foe: {smoothing: 1.0}}
    controllers.balance.pairs: [{left: fl, right: fr, k: 0.0385}, {left: l, right: r, k: 0.0385}]
    controllers.corner:
      type: turn
      v: 0.5
      max_u: 1.0
      pairs: [{left: fl, right: fr, k: 0.5}, {left: l, right: r, k: 0.385}]
# the body's yaw rate for the gaze matched to the body: the kinematic unicycle turns
# exactly at the commanded u (a gyro is a frame late); a skid-steer body answers u
# over several frames, so only its gyro says what it did (docs/gaze.md)
zip:
  platform.robot.model: [unicycle, skid_steer]
  gaze.source: [command, motion]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
metrics: [success, time_to_goal_s, centering_rms_m, tau_err_l_turning, tau_err_r_turning, tau_err_fl_turning]
