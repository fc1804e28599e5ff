# The active-camera ablation of issue 15 (docs/gaze.md): how rotation is kept out of
# the flow, in the straight corridor, the L and the S, both robot bodies, 20 seeds
# (4 variants x 3 worlds x 2 bodies x 20 seeds = 480 runs). A sweep file.
#
#   tauframe sweep configs/suites/gaze.yaml --workers 16             # -> runs/sweeps/gaze/
#   tauframe sweep configs/suites/gaze.yaml --set seeds=3 --workers 1   # the reduced form
#   tauframe report runs/sweeps/gaze
#
# sense_act: the paper's way (fixed camera, sense/act 0.4 / 0.25 s, no derotation,
# the shipped sense/act gains); derotation: fixed camera, continuous, software
# derotation with the platform's omega (duty-scaled gains); active: the camera
# stabilised by the pan joint, continuous, no derotation (navigate_gaze.yaml);
# active_derot: the same plus derotation of what rotation is left (the joint's lag,
# the recentring, a skid-steer body's slip the command did not predict).
description: "Issue 15: sense/act vs software derotation vs active camera vs active camera + derotation, straight / L / S, unicycle and skid-steer, 20 seeds"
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
    controllers.balance.pairs: [{left: fl, right: fr, k: 0.1}, {left: l, right: r, k: 0.1}]
    controllers.corner: {type: turn, v: 0.5, max_u: 1.0}
  derotation:
    gaze.enabled: false
    platform.camera.pan.enabled: false
    tau: {type: radial, form: midpoint, derotate: true}
  active: {}
  active_derot: {tau.derotate: true}
# the body's yaw rate for the gaze matched to the body: the kinematic unicycle turns
# exactly at the commanded u (a gyro is a frame late); a skid-steer body answers u
# over several frames, so only its gyro says what it did (docs/gaze.md)
zip:
  platform.robot.model: [unicycle, skid_steer]
  gaze.source: [command, motion]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
metrics: [success, time_to_goal_s, centering_rms_m, tau_err_l_turning, tau_err_r_turning, tau_err_fl_turning]
