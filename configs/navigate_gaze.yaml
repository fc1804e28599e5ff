# An active camera with continuous steering (issue 15, docs/gaze.md): the body never
# stops turning to sense, while a pan joint under the camera turns it against the
# body's yaw, so the flow the laws steer by carries (almost) no rotation. Any
# pybullet world kind, as configs/navigate.yaml:
#
#   tauframe run configs/navigate_gaze.yaml                                 # straight corridor
#   tauframe run configs/navigate_gaze.yaml --set platform.world.kind=L
#   tauframe run configs/navigate_gaze.yaml --set platform.robot.model=skid_steer --set gaze.source=motion
#   tauframe sweep configs/suites/gaze.yaml --set seeds=3 --workers 2       # the ablation
#
# The pipeline, laws and supervisor are configs/navigate.yaml's (issue 12: one
# supervisor for every world kind; its comments say what each setting is for). Only
# how the body steers between decisions and what the camera does differ:
# - Decisions are still taken from windows of readings, but the steering is spread
#   (supervisor.sense_act.steer: spread): a balancing or single-wall decision's u is
#   sent at u x act_s / (sense_s + act_s) through the act phase and the next sense
#   window, the paper's heading change per cycle without its straight segments.
# - A committed manoeuvre's turn is not spread (commit_steer: full): its u goes on
#   through the sense window. Spread, a commit's 1 rad/s became 0.38, too slow a
#   turn for the bend (S on seeds 0-9: 9/20 spread, 17/20 full).
# - The gaze stabilises the camera through each sense window and brings it back to
#   the body's heading in each act phase (gaze.act_phase: recentre; those frames are
#   not sensed), so every window starts on the body's heading as a fixed camera's
#   does and no heading feedback is needed (follow_k: 0).
# - Short cycles (0.26 + 0.16 s, the paper's duty cycle 0.38): a spread decision
#   takes a whole cycle to act.
# - r from where the lens moves in the camera's image (tau.centre: foe,
#   foe.source: velocity; the flow's FOE where the platform gives no velocity): off
#   the axis by the pan and by the lever arm's swing while the body turns. What
#   rotation the camera keeps (the joint a frame behind a gyro-led skid-steer) is
#   derotated with the platform's omega, which includes the pan rate (tau.derotate).
# gaze.source: command suits the kinematic unicycle; use motion (the gyro) for the
# skid-steer body, whose turn lags its command (configs/suites/gaze.yaml zips them).
# Held out (seeds 20-39, straight corridor / L / S, both bodies): 117/120, against
# navigate.yaml's own sense/act 110/120; every world kind on seed 6108: 123/156,
# against navigate.yaml's 128/156 (docs/gaze.md, fifth pass).
#
# The earlier forms: corridor_L.yaml's supervisor with spread steering (the fourth
# pass) and per-frame continuous decisions (the first passes' `active_frame`
# variant; configs/suites/gaze.yaml at 7cf9e3a).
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
detector: {type: orb, fast_threshold: 10}
flow: {type: pyrlk, win_size: 15, max_level: 3, fb_max_px: 1.0}
tau: {type: radial, form: midpoint, derotate: true, centre: foe, foe: {source: velocity}}
rois: {type: paper5, statistic: median, min_count: 5}
controllers:
  balance:
    type: tau_balancing
    v: 1.0
    max_u: 1.0
    fallback_ratio: 2.26
    pairs:
      - {left: fl, right: fr, k: 0.1}
      - {left: l, right: r, k: 0.1}
  corner: {type: turn, v: 0.5, max_u: 1.0}
  wall_left: {type: single_wall, roi: fl, side: left, k: 1.0, c: auto, c_min: 1.0, c_min_m: 1.0, c_max: 4.0, v: 1.0, max_u: 1.0,
              fallback: l, align_k: 2.0}
  wall_right: {type: single_wall, roi: fr, side: right, k: 1.0, c: auto, c_min: 1.0, c_min_m: 1.0, c_max: 4.0, v: 1.0, max_u: 1.0,
               fallback: r, align_k: 2.0}
gaze: {enabled: true, source: command, act_phase: recentre, follow_k: 0.0, turn_with_body: false,
       recentre_rate_rad_s: 2.0}
supervisor:
  redetect: {max_features: 250, min_ratio: 0.7, min_tracks: 100}
  sense_act: {enabled: true, sense_s: 0.26, act_s: 0.16, discard: 0.25, act_until: heading, max_act_s: 1.5,
              statistic: median, min_fraction: 0.5, steer: spread, commit_steer: full}
  classify: {turn_tau_s: 4.0, flat: 1.35, wall_windows: 3, fit_ahead: true}
  commit: {min_u: 1.0, min_heading_rad: 0.5, max_heading_rad: 2.8, min_dwell_s: 2.0, open_rise: 0.4,
           rise_max_turn_rad: 0.1, continue_max_rad: 1.0, exit_windows: 2, exit_free_m: 1.5, near_m: 0.8,
           speed: 0.3, memory_s: 10.0, forget_open_s: 1.0, exit_on: room,
           free_margin: 0.09, approach_m: 2.0, approach_speed: 0.5, fit_target: true,
           along_wall: true}
  blind: {action: recover, speed: 0.3, clearance_m: 1.0, max_turn_rad: 2.7}
  headway_s: 2.0
  unseen_speed: 0.5
  rules:
    - {when: corridor, use: balance}
    - {when: turn, use: corner}
    - {when: wall_left, use: wall_left}
    - {when: wall_right, use: wall_right}
    - {when: any, use: balance}
