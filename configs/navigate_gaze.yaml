# An active camera with continuous steering (issue 15, docs/gaze.md): no sense/act
# phases, while a pan joint under the camera turns it against the body's yaw, so the
# flow the laws steer by carries (almost) no rotation. Any pybullet world kind:
#
#   tauframe run configs/navigate_gaze.yaml                                 # straight corridor
#   tauframe run configs/navigate_gaze.yaml --set platform.world.kind=L
#   tauframe run configs/navigate_gaze.yaml --set platform.robot.model=skid_steer
#   tauframe sweep configs/suites/gaze.yaml --set seeds=3 --workers 1       # the ablation
#
# The pipeline and supervisor are corridor_L.yaml's (the paper's: balance, corner,
# blind: slow), not navigate.yaml's, whose issue-12 gates are tuned for sense/act
# windows. What differs from corridor_L.yaml: sense_act.enabled false; the pan joint
# (platform.camera.pan) and the gaze section; the gains scaled by the sense/act duty
# cycle (0.25 / 0.65 = 0.385), since a continuous law acts on every frame where
# sense/act acted a third of the time (docs/ablations.md, continuous_k038); each
# decision from the per-ROI median of the last 0.4 s of readings
# (supervisor.sense_act.window_s, as a sense window averaged them), a ROI's median
# only where half the window's frames had a reading (min_fraction: one frame's
# outlier in the central ROI, near the FOE, otherwise reads as a wall ahead); r from
# the focus of expansion (a stabilised camera does not look where the body goes); in
# a turn the camera stays stabilised (gaze.turn_camera: stabilise): turning with the
# body, with no sense/act and no derotation, its tau read rotation (docs/gaze.md).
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
tau: {type: radial, form: midpoint, derotate: false, centre: foe, foe: {smoothing: 1.0}}
rois: {type: paper5, statistic: median, min_count: 5}
controllers:
  balance:
    type: tau_balancing
    v: 1.0
    max_u: 1.0
    pairs:
      - {left: fl, right: fr, k: 0.0385}
      - {left: l, right: r, k: 0.0385}
  corner:
    type: turn
    v: 0.5
    max_u: 1.0
    pairs:
      - {left: fl, right: fr, k: 0.5}
      - {left: l, right: r, k: 0.385}
gaze: {enabled: true, source: motion, range_rad: 0.9, recentre_rate_rad_s: 1.5, settle_s: 0.5, handling: discard,
       turn_camera: stabilise}
supervisor:
  redetect: {max_features: 250, min_ratio: 0.7, min_tracks: 100}
  sense_act: {enabled: false, window_s: 0.4, min_fraction: 0.5}
  classify: {turn_tau_s: 4.0}
  blind: {action: slow, speed: 0.3}
  rules:
    - {when: corridor, use: balance}
    - {when: turn, use: corner}
    - {when: any, use: balance}
