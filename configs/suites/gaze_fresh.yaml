# The check of issue 15's targets on seeds not used while tuning (docs/gaze.md):
# gaze.yaml's sense_act and active_derot variants only (here `active`: the base,
# navigate_gaze.yaml, as shipped), straight corridor / L / S, both
# bodies, seeds 6000-6002 (2 x 3 x 2 x 3 = 36 runs).
#
#   nice -n 10 tauframe sweep configs/suites/gaze_fresh.yaml --workers 1 --out runs/sweeps/gaze_fresh
#
# The variants are gaze.yaml's, written out again (a sweep file has one base).
description: "Issue 15 on fresh seeds: sense/act vs active camera, straight / L / S, unicycle and skid-steer, seeds 6000-6002"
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
  active: {}
# the body's yaw rate for the gaze matched to the body: the kinematic unicycle turns
# exactly at the commanded u (a gyro is a frame late); a skid-steer body answers u
# over several frames, so only its gyro says what it did (docs/gaze.md)
zip:
  platform.robot.model: [unicycle, skid_steer]
  gaze.source: [command, motion]
seeds: [6000, 6001, 6002]
metrics: [success, time_to_goal_s, centering_rms_m, tau_err_l_turning, tau_err_r_turning, tau_err_fl_turning]
