"""TUM RGB-D and EuRoC/ASL folders written from a synthetic scene (real PNGs via
cv2), for the replay's and eval-tau's tests."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from tauframe.core.synthetic import PlaneScene
from tauframe.core.types import Frame

T0 = 1305031250.0  # TUM's timestamps are Unix seconds
#: EuRoC's cam0 -> body rotation (sensor.yaml of MH_01), not a multiple of 90 degrees
R_BS = np.array(
    [
        [0.0148655429818, -0.999880929698, 0.00414029679422],
        [0.999557249008, 0.0149672133247, 0.025715529948],
        [-0.0257744366974, 0.00375618835797, 0.999660727178],
    ]
)


def quaternion(R: np.ndarray) -> np.ndarray:
    """x y z w of a rotation matrix (the test's own inverse of quaternion_matrix)."""
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return np.array([x, y, z, w])


def write_tum(folder: Path, frames: list[Frame], scene: PlaneScene, header: str = "") -> Path:
    """A TUM RGB-D folder: colour PNGs, 16-bit depth PNGs (value = 5000 x metres,
    3 ms after each image, as the Kinect's streams are not in step) and a 100 Hz
    motion-capture trajectory of the camera."""
    (folder / "rgb").mkdir(parents=True)
    (folder / "depth").mkdir()
    rgb, depth = ["# color images\n" + header], ["# depth maps\n"]
    for f in frames:
        t = T0 + f.t
        assert cv2.imwrite(
            str(folder / f"rgb/{t:.6f}.png"), cv2.cvtColor(f.image, cv2.COLOR_GRAY2BGR)
        )
        assert f.truth is not None and f.truth.depth is not None
        d = np.clip(f.truth.depth * 5000, 0, 65535).astype(np.uint16)
        assert cv2.imwrite(str(folder / f"depth/{t + 0.003:.6f}.png"), d)
        rgb.append(f"{t:.6f} rgb/{t:.6f}.png\n")
        depth.append(f"{t + 0.003:.6f} depth/{t + 0.003:.6f}.png\n")
    (folder / "rgb.txt").write_text("".join(rgb))
    (folder / "depth.txt").write_text("".join(depth))
    gt = ["# timestamp tx ty tz qx qy qz qw\n"]
    for t in np.arange(-0.05, frames[-1].t + 0.05, 0.01):
        R, C = scene.pose(float(t))
        gt.append(" ".join(f"{x:.9f}" for x in (T0 + t, *C, *quaternion(R))) + "\n")
    (folder / "groundtruth.txt").write_text("".join(gt))
    return folder


def write_euroc(folder: Path, frames: list[Frame], scene: PlaneScene) -> Path:
    """An EuRoC/ASL folder: cam0 (rotated into the body by EuRoC's T_BS) and a 200 Hz
    gyro in the body (= IMU) frame."""
    cam = folder / "mav0" / "cam0"
    (cam / "data").mkdir(parents=True)
    lines = ["#timestamp [ns],filename\n"]
    for f in frames:
        ns = 1403636579763555584 + round(f.t * 1e9)
        assert cv2.imwrite(str(cam / "data" / f"{ns}.png"), f.image)
        lines.append(f"{ns},{ns}.png\n")
    (cam / "data.csv").write_text("".join(lines))
    k = frames[0].camera
    T = np.eye(4)
    T[:3, :3] = R_BS
    (cam / "sensor.yaml").write_text(
        "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
        f"  data: [{', '.join(repr(float(x)) for x in T.ravel())}]\n"
        f"rate_hz: 30\nresolution: [{k.width}, {k.height}]\ncamera_model: pinhole\n"
        f"intrinsics: [{k.fx}, {k.fy}, {k.cx}, {k.cy}] #fu, fv, cu, cv\n"
        "distortion_model: radial-tangential\ndistortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n"
    )
    imu = folder / "mav0" / "imu0"
    imu.mkdir()
    w_body = R_BS @ scene.omega()
    rows = ["#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y,w_RS_S_z,a_x,a_y,a_z\n"]
    for t in np.arange(-0.05, frames[-1].t + 0.05, 0.005):
        ns = 1403636579763555584 + round(t * 1e9)
        rows.append(f"{ns},{w_body[0]},{w_body[1]},{w_body[2]},0,0,9.81\n")
    (imu / "data.csv").write_text("".join(rows))
    (imu / "sensor.yaml").write_text(
        "sensor_type: imu\nT_BS:\n  cols: 4\n  rows: 4\n"
        "  data: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]\n"
    )
    return folder
