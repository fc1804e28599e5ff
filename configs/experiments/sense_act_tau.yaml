# The paper's Fig. 5 (docs/fig5.md): perceived against geometric tau of one
# feature-rich patch on the left wall, the robot driving straight, turning away
# from it and towards it at 0.5 m/s, without and with sense/act (0.4 s / 0.25 s).
# A sweep file (tauframe sweep), not a pipeline config.
#
#   tauframe sweep configs/experiments/sense_act_tau.yaml     # -> runs/sweeps/sense_act_tau/ (12 runs)
#   tauframe report runs/sweeps/sense_act_tau --roi left      # tau_compare.png = Fig. 5
#
# The third panel (issue 15, docs/gaze.md): the same script, continuous, with the
# camera on a pan joint stabilised by the gaze, r from the focus of expansion
# (stabilised), and from the principal point (stabilised_pp) for comparison. The
# script is open loop and kinematic: the gaze cancels the commanded u
# (source: command) and does not steer the body (follow_k: 0).
description: "Fig. 5: tau of a patch on the left wall, scripted straight / away / towards motion at 0.5 m/s, continuous versus sense/act (0.4 s / 0.25 s) versus continuous with the camera stabilised by a pan joint; tau = |r| / |dr/dt|, not derotated."
base: sense_act_tau_base.yaml
variants:
  continuous: {supervisor.sense_act.enabled: false}
  sense_act: {supervisor.sense_act: {enabled: true, sense_s: 0.4, act_s: 0.25, discard: 0.25}}
  stabilised: &stab {supervisor.sense_act.enabled: false, platform.camera.pan.enabled: true, gaze: {enabled: true, source: command, follow_k: 0.0}, tau.centre: foe, tau.foe.smoothing: 1.0}
  stabilised_pp: {<<: *stab, tau.centre: principal_point}
seeds: 3
metrics: [tau_err_left, tau_err_left_straight, tau_err_left_turning, tau_err_left_sense, tau_err_left_act]
