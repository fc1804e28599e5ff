# An active camera with continuous steering (issue 15, docs/gaze.md): the body never
# stops turning to sense, while a pan joint under the camera turns it against the
# body's yaw, so the flow the laws steer by carries (almost) no rotation. Any
# pybullet world kind:
#
#   tauframe run configs/navigate_gaze.yaml                                 # straight corridor
#   tauframe run configs/navigate_gaze.yaml --set platform.world.kind=L
#   tauframe run configs/navigate_gaze.yaml --set platform.robot.model=skid_steer --set gaze.source=motion
#   tauframe sweep configs/suites/gaze.yaml --set seeds=3 --workers 2       # the ablation
#
# The pipeline and supervisor are corridor_L.yaml's (the paper's: balance, corner,
# blind: slow) with the paper's gains. Decisions are still taken from windows of
# readings, but the steering is spread (supervisor.sense_act.steer: spread): a
# decision's u is sent at u x act_s / (sense_s + act_s) through the act phase and
# the next sense window, the paper's heading change per cycle without its straight
# sensing segments. The gaze stabilises the camera through each sense window and
# brings it back to the body's heading in each act phase (gaze.act_phase:
# recentre; those frames are not sensed), so every window starts on the body's
# heading as a fixed camera's does and no heading feedback is needed (follow_k: 0).
# Short cycles (0.26 + 0.16 s, the paper's duty cycle 0.38): a spread decision
# takes a whole cycle to act, and the shorter cycle was measured better than
# 0.4 + 0.25 s (docs/gaze.md, fourth pass). r from where the lens moves in the
# camera's image (tau.centre: foe, foe.source: velocity; the flow's FOE where the
# platform gives no velocity): off the axis by the pan and by the lever arm's swing
# while the body turns. What rotation the camera keeps (the joint a frame behind a
# gyro-led skid-steer) is derotated with the platform's omega, which includes the
# pan rate (tau.derotate: true; held out on seeds 10-19: 55/60 with it, 49/60 without).
# gaze.source: command suits the kinematic unicycle; use motion (the gyro) for the
# skid-steer body, whose turn lags its command (configs/suites/gaze.yaml zips them).
#
# The earlier form (per-frame continuous decisions on a 0.4 s reading median, the
# gains scaled by 0.385, follow_k 1) is the ablation's `active_frame` variant.
version: 1
seed: 0
platform:
  type: pybullet
  seed: 0
  world: {kind: corridor, width_m: 3.85, wall_height_m: 2.5}
  texture: {kind: bernoulli, p: 0.08, cell_m: 0.1}
  camera:
    width: 320
    height: 240
    hfov_rad: 1.518
    fps: 15
    height_m: 0.4
    pan: {enabled: true, range_rad: 1.2, max_rate_rad_s: 2.0, max_accel_rad_s2: 20.0, lag_s: 0.0}
  robot: {model: unicycle, radius_m: 0.3, jitter_offset_m: 0.1, jitter_yaw_rad: 0.05}
  renderer: auto
  max_time_s: 90
detector: {type: orb}
flow: {type: pyrlk, win_size: 15, max_level: 3, fb_max_px: 1.0}
tau: {type: radial, form: midpoint, derotate: true, centre: foe, foe: {source: velocity}}
rois: {type: paper5, statistic: median, min_count: 5}
controllers:
  balance:
    type: tau_balancing
    v: 1.0
    max_u: 1.0
    pairs:
      - {left: fl, right: fr, k: 0.1}
      - {left: l, right: r, k: 0.1}
  corner: {type: turn, v: 0.5, max_u: 1.0}
gaze: {enabled: true, source: command, act_phase: recentre, follow_k: 0.0, turn_with_body: false,
       recentre_rate_rad_s: 2.0}
supervisor:
  redetect: {max_features: 250, min_ratio: 0.7, min_tracks: 100}
  sense_act: {enabled: true, sense_s: 0.26, act_s: 0.16, discard: 0.25, steer: spread}
  classify: {turn_tau_s: 4.0}
  blind: {action: slow, speed: 0.3}
  rules:
    - {when: corridor, use: balance}
    - {when: turn, use: corner}
    - {when: any, use: balance}
