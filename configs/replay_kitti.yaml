# Replay of the real KITTI turning sequence in ../shared/data (run from the project
# root). The sequence turns ~98 degrees, so derotation with the pose-derived angular
# velocity is on: without it tau is dominated by rotational flow.
# The tau centre is the focus of expansion at the image of the camera's velocity,
# which the replay takes from the same poses (velocity_from_poses, as odometry).
# derotation: exact undoes the interval's rotation exactly (the linear rotational flow
# leaves 1-3 % of tau at 2.5 deg per frame) and at: frame reads the current frame's
# tau (the forward difference is the previous frame's, dt / tau high). Measured
# against the independent truths (docs/perception.md, "Which perception
# configs/replay_kitti.yaml ships"): every ROI within 0.973-1.002x on kitti_turn_seq
# and 0.983-1.043x on kitti_forward_ch8 (linear, interval: 0.980-1.032x and
# 0.999-1.059x). The flow's own FOE, the principal point, rois.estimator:
# divergence | radius_weighted and the median were compared too and did not do better.
version: 1
platform:
  type: replay
  path: ../shared/data/kitti_turn_seq
  fps: 10.0
  velocity_from_poses: true
detector: {type: orb}
flow: {type: pyrlk, win_size: 21, max_level: 3, fb_max_px: 1.0}
tau:
  type: magnitude
  centre: foe
  foe: {source: velocity}
  derotate: true
  derotation: exact
  at: frame
rois: {type: paper5, statistic: trimmed_mean, trim: 0.15, min_count: 5}
controllers:
  balance: {type: tau_balancing}
supervisor:
  redetect: {max_features: 500, min_ratio: 0.7, min_tracks: 150}
  sense_act: {enabled: false}
