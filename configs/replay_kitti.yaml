# Replay of the real KITTI turning sequence in ../shared/data (run from the project
# root). The sequence turns ~98 degrees, so derotation with the pose-derived angular
# velocity is on: without it tau is dominated by rotational flow.
# The centre and the ROI value are the best measured against the independent truths
# (docs/perception.md, "Which perception configs/replay_kitti.yaml ships"):
# centre: foe, rois.estimator: divergence | radius_weighted | flow_weighted and the
# median were compared on kitti_turn_seq and kitti_forward_ch8 and none did better.
version: 1
platform:
  type: replay
  path: ../shared/data/kitti_turn_seq
  fps: 10.0
detector: {type: orb}
flow: {type: pyrlk, win_size: 21, max_level: 3, fb_max_px: 1.0}
tau: {type: magnitude, centre: principal_point, derotate: true}
rois: {type: paper5, statistic: trimmed_mean, trim: 0.15, min_count: 5}
controllers:
  balance: {type: tau_balancing}
supervisor:
  redetect: {max_features: 500, min_ratio: 0.7, min_tracks: 150}
  sense_act: {enabled: false}
