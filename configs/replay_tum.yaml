# Replay of the real TUM RGB-D excerpt in ../shared/data (run from the project root):
# a hand-held Kinect rotating fast (roll, pitch, yaw) with almost no translation.
# The replay reads rgb.txt, depth.txt and groundtruth.txt (source: auto finds the
# layout), takes the Freiburg 1 calibration named in rgb.txt's header, undistorts the
# images, and derives the angular velocity from the motion capture for derotation.
# The signed radial estimator drops receding features (this camera also backs away
# at up to 0.09 m/s, which an unsigned |r| / |dr/dt| would read as an approach), and
# min_snr drops features whose radial flow does not stand out of the frame's
# tangential flow (what tracking noise, the Kinect's rolling shutter and the error
# of the motion-capture rate leave after derotation: ~30-50 px/s here).
# docs/perception.md has the measured figures.
version: 1
platform:
  type: replay
  path: ../shared/data/tum_fr1_rpy_f600-659
detector: {type: orb}
flow: {type: pyrlk, win_size: 21, max_level: 3, fb_max_px: 1.0}
tau: {type: radial, centre: principal_point, derotate: true, min_snr: 3.0}
rois: {type: paper5, statistic: trimmed_mean, trim: 0.15, min_count: 5}
controllers:
  balance: {type: tau_balancing}
supervisor:
  redetect: {max_features: 500, min_ratio: 0.7, min_tracks: 150}
  sense_act: {enabled: false}
