# One pipeline and supervisor for every world kind, with no edits (issue 12):
# corridors, L turns either way, S, U, Z, a single wall on either side, an obstacle
# in the way (open_box: a box in an 8 m hall). Pick the world on the command line:
#
#   tauframe run configs/navigate.yaml                                   # straight corridor
#   tauframe run configs/navigate.yaml --set platform.world.kind=L --set platform.world.turn=right
#   tauframe run configs/navigate.yaml --set platform.world.kind=single_wall --set platform.world.wall_side=right
#   tauframe run configs/navigate.yaml --set platform.world.kind=open_box
#   tauframe run configs/navigate.yaml --set platform.robot.model=skid_steer
#   tauframe run configs/navigate.yaml --set platform.world.kind=T --set platform.world.turn=right \
#       --set supervisor.commit.prefer=right
#
# What makes it general (docs/control.md, "The supervisor"): the wall ahead is found
# without features on it (all ROIs reading one tau: classify.flat); a classified turn
# is committed, in a direction chosen once (the side whose wall was seen to end:
# commit.open_rise; both, a T: commit.prefer), until the measured heading has changed
# and the view is no longer "turn" (supervisor.commit); while turning, act phases last
# until the measured heading change is reached, so a slow skid-steer body turns by
# what was asked (sense_act.act_until: heading); the blind fallback never creeps into
# what it last saw (blind: recover); headway_s caps the speed by the nearest point
# seen. At a T the branch is supervisor.commit.prefer (set it with platform.world.turn);
# with none set, a tie of openings goes to the readings (open_side), not a fixed side.
# Against the failures measured in docs/robustness.md: a rise while the measured heading
# changes is not an opening (commit.rise_max_turn_rad) unless, within 2 s, only the
# other side's outer ROI is seen along a wall (commit.confirm_rise_s), a completed
# turn is not carried into the next corner (commit.continue_max_rad) but is not undone
# by one side's view straight after a rotation in place (commit.reverse_min_m), a T read by the
# memory gives way to clearly more room on one side (commit.free_margin; with a branch
# asked, read with the taus levelled for the heading's yaw: commit.free_level), a manoeuvre
# ends only after two "corridor again" windows (commit.exit_windows) and turns at no
# more than 0.3 m/s (commit.speed: the skid-steer body barely turns at 1 m/s), a
# one-sided class needs three windows in a row (classify.wall_windows) and the
# single-wall set point is bounded to 1-4 s (c_min, c_max). On sparse walls (issue 12's suite: posters, realistic):
# a ROI's window value is the median of at least half the window's frames
# (sense_act.statistic, min_fraction), no faster than 0.5 m/s while a side has no reading
# or before the first decision (unseen_speed). Sharp corners: a manoeuvre starts when
# an inner ROI is nearer than 0.8 m (commit.near_m) and ends only with 1.5 m of room
# ahead (commit.exit_free_m); openings are remembered 10 s; turns at >= 1 rad/s.
# Wrong-way corners (docs/control.md): the direction is the outermost mirrored pair's
# when it differs by 5 % (the inner ROIs see the wall ahead, biased by the yaw), the
# side with the far nearest reading when no pair is complete, the nearer side at a
# corner sharper than 90 degrees (its outer wall comes back on the open side); a blind
# rotation turns back at 2.7 rad from the course the robot came along (the heading
# averaged while driving straight on: blind.max_turn_rad); a
# manoeuvre ends on the measured heading and room ahead, not the class
# (commit.exit_on: room: the off-centre start's imbalance held "turn" for 2 rad).
# A classified turn is driven towards, straight at 0.5 m/s, until the inner ROIs see
# the wall ahead within 2 m, and turned there (commit.approach_m): turned where it was
# classified, 4 m before the wall, a 3 m corner was turned before its opening began.
# A single-wall law whose outer ROI has no reading uses the same side's inner ROI,
# scaled to the outer one's angle (fallback), instead of driving straight on.
# ORB's FAST corner threshold is 10, not 20: low-contrast walls (the realistic
# textures) give more corners to track (every world kind, seeds 6104 and 6105:
# 223/312 against 218).
# A blind creep stops on a frame, sensed after three straight commands, that sees the
# way ahead within clearance_m (built in, no setting).
# A wall's side is its plane fit's (1/tau linear in image x), not the side of the ROIs
# its features fall in: yawed at a wall, its far part shows across the image centre.
# The single-wall laws also turn parallel to their wall's vanishing direction (align_k).
# A turn starts on the decision its approach ends at, whatever that window's class; a
# tie of the taus goes to the side whose outer ROI alone is empty; a blind creep's room
# is the nearest its sense window saw; the single-wall set point is a distance when
# the robot slows; with no complete pair the balancing law balances the sides
# (fallback_ratio). Every world kind, seeds 6104 + 6105: 234 -> 251 of 312.
# The walls' plane fits also steer the manoeuvres: a wall across the way seen in two
# side ROIs is "turn" as if the centre read it (classify.fit_ahead); a corner turns
# away from the side whose outer ROI still sees its wall along the path
# (commit.along_wall); a turn met at an angle ends once turned by the wall's angle
# (commit.fit_target), and is not carried on into a wall that converges on its side;
# the single-wall set point is at least 1 m along the ROI's ray (c_min_m). Every world
# kind, fresh seeds 6106 + 6107: 239 -> 261 of 312.
# An opening is forgotten when, a second or more after its rise, that side's outer ROI
# fits its wall along the path again (commit.forget_open_s): on sparse walls a rise of
# a few features chose corners 6 s later. Seeds 6106 + 6107: 261 -> 265 of 312.
# The single-wall laws' gain is k 0.5 (1.0 before 2026-12-24): at 1.0 each decision
# overcorrected the last (u between its limits act phase after act phase), which the
# skid-steer body, once it followed its commands, turned off its wall and went blind.
# A blind frame in a sense window's discarded lead does not stop a law's drive.
# A classified turn's approach also ends 5 m past where its side was first seen to
# open (commit.approach_open_m): a 135 degree corner's wall ahead comes within 2 m
# only 7 m past its opening, too late for a 1 m turning radius; a turn begun so
# turns at least 1.2 rad before it may end (approach_open_rad).
# The balancing law, near a wall's end (2026-12-25): the inner pair may not turn the
# robot towards a side its outer pair reads 2 times nearer (near_ratio), and no turn
# faster than 0.2 rad/s towards a side whose outer ROI read within 10 s and reads
# nothing now (unseen_max_u, unseen_recent_s): at a 45 degree L the inner ROI looked
# past the inner corner and the law turned into it. Quick form, seeds 0-2, 13 worlds:
# 1498 -> 1520 of 1656 (docs/robustness.md; the 45 degree L 126 -> 139 of 144, the
# 90 degree L right 140 -> 136, the Ts 280 -> 275).
# Results, and what still fails: docs/robustness.md.
version: 1
seed: 0
platform:
  type: pybullet
  seed: 0
  world: {kind: corridor, width_m: 3.85, wall_height_m: 2.5}
  texture: {kind: bernoulli, p: 0.08, cell_m: 0.1}
  camera: {width: 320, height: 240, hfov_rad: 1.518, fps: 15, height_m: 0.4}
  robot: {model: unicycle, radius_m: 0.3, jitter_offset_m: 0.1, jitter_yaw_rad: 0.05}
  renderer: auto
  max_time_s: 90
detector: {type: orb, fast_threshold: 10}
flow: {type: pyrlk, win_size: 15, max_level: 3, fb_max_px: 1.0}
tau: {type: radial, form: midpoint, derotate: true}
rois: {type: paper5, statistic: median, min_count: 5}
controllers:
  balance:
    type: tau_balancing
    v: 1.0
    max_u: 1.0
    fallback_ratio: 2.26  # no complete pair: the sides' taus, an inner one scaled to fl/fr
    near_ratio: 2.0       # the outer pair alone when it reads one side 2x nearer
    unseen_max_u: 0.2     # towards a side whose outer ROI went bare ...
    unseen_recent_s: 10.0 # ... within 10 s (a single wall's open side never read)
    pairs:
      - {left: fl, right: fr, k: 0.1}
      - {left: l, right: r, k: 0.1}
  corner: {type: turn, v: 0.5, max_u: 1.0}
  wall_left: {type: single_wall, roi: fl, side: left, k: 0.5, c: auto, c_min: 1.0, c_min_m: 1.0, c_max: 4.0, v: 1.0, max_u: 1.0,
              fallback: l, align_k: 2.0}
  wall_right: {type: single_wall, roi: fr, side: right, k: 0.5, c: auto, c_min: 1.0, c_min_m: 1.0, c_max: 4.0, v: 1.0, max_u: 1.0,
               fallback: r, align_k: 2.0}
supervisor:
  redetect: {max_features: 250, min_ratio: 0.7, min_tracks: 100}
  sense_act: {enabled: true, sense_s: 0.4, act_s: 0.25, discard: 0.25, act_until: heading, max_act_s: 1.5,
              statistic: median, min_fraction: 0.5}
  classify: {turn_tau_s: 4.0, flat: 1.35, wall_windows: 3, fit_ahead: true}
  commit: {min_u: 1.0, min_heading_rad: 0.5, max_heading_rad: 2.8, min_dwell_s: 2.0, open_rise: 0.4,
           rise_max_turn_rad: 0.1, confirm_rise_s: 2.0, continue_max_rad: 1.0, exit_windows: 2, exit_free_m: 1.5, near_m: 0.8,
           speed: 0.3, memory_s: 10.0, forget_open_s: 1.0, exit_on: room,
           free_margin: 0.09, approach_m: 2.0, approach_speed: 0.5, approach_open_m: 5.0, fit_target: true,
           along_wall: true, reverse_min_m: 0.5, free_level: true}
  blind: {action: recover, speed: 0.3, clearance_m: 1.0, max_turn_rad: 2.7}
  headway_s: 2.0     # no faster than reaches the nearest point seen in 2 s
  unseen_speed: 0.5  # no faster while a side has no reading, or before the first decision
  rules:
    - {when: corridor, use: balance}
    - {when: turn, use: corner}
    - {when: wall_left, use: wall_left}
    - {when: wall_right, use: wall_right}
    - {when: any, use: balance}
