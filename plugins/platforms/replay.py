"""Replay of recorded frames (open loop): image folders, videos (:mod:`.videos`),
KITTI-style folders, TUM RGB-D and EuRoC/ASL folders (:mod:`.datasets`).

It yields the recorded frames with their timestamps and whatever ground truth came
with them, and records the commands the pipeline would have sent. A KITTI folder
also yields the camera's angular velocity from consecutive poses, which is what
derotation needs on a turning sequence.

Bad frames — an image that cannot be read, a video frame that cannot be decoded
(corrupt or truncated file), a frame whose size differs from the first, a
timestamp not later than the previous frame's — stop the replay with a one-line
DataError naming the file and frame (``on_bad_frame: error``, the default), or are
left out with one warning line each and counted as ``frames_skipped`` in
summary.json (``on_bad_frame: skip``). Problems of the recording as a whole (no
images, counts that do not match, poses that are not finite rotations) are always
errors: skipping cannot make them right.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from tauframe.config.settings import Intrinsics
from tauframe.core.geometry import rotation_vector, velocity
from tauframe.core.stages import OpenLoopPlatform
from tauframe.core.types import (
    CameraModel,
    Command,
    FloatArray,
    Frame,
    Image,
    Truth,
    camera_for,
    size_change,
)
from tauframe.errors import DataError
from tauframe.extend.hookspecs import Register, hookimpl
from tauframe.io.datafiles import (
    IMAGE_SUFFIXES,
    natural_key,
    read_calib,
    read_image,
    read_poses,
    read_times,
    unreadable,
)

from .datasets import DatasetReplay, detect, open_euroc, open_tum
from .videos import VideoReader, open_video


class ReplayConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    path: str = Field(description="image folder, video file or KITTI-style folder")
    source: Literal["auto", "images", "video", "kitti", "tum", "euroc"] = "auto"
    fps: float = Field(10.0, gt=0.0, description="frame rate when there are no timestamps")
    timestamps: str | None = Field(None, description="file with one time in seconds per line")
    start: int = Field(0, ge=0)
    stop: int | None = Field(None, ge=1, description="frame index to stop before")
    stride: int = Field(1, ge=1)
    camera: Intrinsics | None = None
    hfov_deg: float = Field(60.0, gt=0, lt=180, description="used without intrinsics")
    omega_from_poses: bool = Field(True, description="angular velocity from poses (EuRoC: gyro)")
    velocity_from_poses: bool = Field(
        False, description="the camera's velocity from the poses, as odometry (foe.source)"
    )
    distortion: list[float] | None = Field(
        None, description="OpenCV k1 k2 p1 p2 [k3]; default: the recording's (EuRoC, TUM)"
    )
    undistort: bool = Field(True, description="remap images to the pinhole camera if distorted")
    on_bad_frame: Literal["error", "skip"] = Field(
        "error", description="unreadable, resized or out-of-order frames: stop, or skip them"
    )

    @model_validator(mode="after")
    def _range(self) -> ReplayConfig:
        if self.stop is not None and self.stop <= self.start:
            raise ValueError(f"stop ({self.stop}) must be greater than start ({self.start})")
        return self


log = logging.getLogger(__name__)


class ReplayPlatform(OpenLoopPlatform):
    name: ClassVar[str] = "replay"
    Config: ClassVar[type[BaseModel]] = ReplayConfig

    def __init__(self, config: ReplayConfig) -> None:
        self.config = config
        self.path = Path(config.path).expanduser()
        if not self.path.exists():
            raise DataError(f"platform.path: {self.path}: no such file or directory")
        self.source = self._source()
        self.commands: list[tuple[int, float, float]] = []
        self.skipped = 0
        self._skip = config.on_bad_frame == "skip"
        self._files: list[Path] = []
        self._poses: FloatArray | None = None
        self._times: FloatArray | None = None
        self._K: Intrinsics | None = None  # from calib.txt
        self._rec: DatasetReplay | None = None  # a TUM or EuRoC folder
        self.total_frames: int | None = None
        if self.source == "video":
            if not self.path.is_file():
                raise DataError(f"platform.path: {self.path}: not a video file")
            if self.config.timestamps:
                self._times = read_times(self._timestamps_file(), not self._skip)
        else:
            self._open_folder()
            self.total_frames = len(self._indices())
            if not self.total_frames:
                raise DataError(
                    f"platform.start: {self.config.start} is past the last of the"
                    f" {len(self._files)} images in {self.path}"
                )

    def _timestamps_file(self) -> Path:
        file = Path(self.config.timestamps or "").expanduser()
        if not file.is_file():
            raise DataError(f"platform.timestamps: {file}: no such file")
        return file

    def _source(self) -> str:
        if self.config.source != "auto":
            return self.config.source
        if self.path.is_file():
            return "video"
        dataset = detect(self.path)
        if dataset is not None:
            return dataset
        if (self.path / "image_0").is_dir() or (self.path / "poses.txt").is_file():
            return "kitti"
        return "images"

    def _open_folder(self) -> None:
        if self.source in ("tum", "euroc"):
            self._open_dataset()
            return
        folder = self.path / "image_0" if (self.path / "image_0").is_dir() else self.path
        if not folder.is_dir():
            raise DataError(f"platform.path: {folder}: not a folder of images")
        self._files = sorted(
            (p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES), key=natural_key
        )
        if not self._files:
            raise DataError(
                f"platform.path: {folder}: no images ({', '.join(sorted(IMAGE_SUFFIXES))})"
            )
        times_file = self._timestamps_file() if self.config.timestamps else None
        if times_file is None and self.source == "kitti" and (self.path / "times.txt").is_file():
            times_file = self.path / "times.txt"
        if times_file is not None:
            self._times = read_times(times_file, not self._skip)
            self._check_count(times_file, len(self._times))
        if self.source == "kitti":
            poses_file = self.path / "poses.txt"
            if poses_file.is_file():
                self._poses = read_poses(poses_file)
                self._check_count(poses_file, len(self._poses))
            calib = self.path / "calib.txt"
            if calib.is_file() and self.config.camera is None:
                fx, fy, cx, cy = read_calib(calib)
                self._K = Intrinsics(fx=fx, fy=fy, cx=cx, cy=cy)

    def _check_count(self, file: Path, n: int) -> None:
        if n != len(self._files):
            raise DataError(f"{file}: {n} entries for {len(self._files)} images; counts must match")

    def _indices(self) -> list[int]:
        stop = self.config.stop if self.config.stop is not None else len(self._files)
        return list(range(self.config.start, min(stop, len(self._files)), self.config.stride))

    def _camera(self, width: int, height: int) -> CameraModel:
        """The configured intrinsics, else a KITTI folder's calib.txt, else hfov_deg."""
        if self.config.camera is None and self._K is not None:
            source = self._rec.rec.calibration if self._rec else f"{self.path / 'calib.txt'}: P0"
            return camera_for(self._K, self.config.hfov_deg, width, height, source)
        return camera_for(self.config.camera, self.config.hfov_deg, width, height)

    def frames(self) -> Iterator[Frame]:
        if self.source == "video":
            yield from self._video_frames()
            return
        indices = self._indices()
        camera: CameraModel | None = None
        previous: tuple[int, float] | None = None  # index and time of the last frame yielded
        for n, i in enumerate(indices):
            image, said = read_image(self._files[i])  # libpng's words in our one line
            if image is None:
                self._bad(unreadable(self._files[i], i, said))
                continue
            image = self._rec.image(image) if self._rec is not None else image
            if not self._fits(camera, image, i, self._files[i]):
                continue
            camera = camera or self._camera(image.shape[1], image.shape[0])
            t = self._time(i)
            if not self._in_order(previous, t, i, self._files[i]):
                continue
            following = indices[n + 1] if n + 1 < len(indices) else None
            omega, truth = self._pose_truth(previous[0] if previous else None, i, following)
            if self._rec is not None:  # TUM depth maps, EuRoC gyro
                span = (previous[1], t) if previous else (t, self._time(following or i))
                got = self._rec.extras(span, i, omega, truth, camera, self.config.omega_from_poses)
                if isinstance(got, str):
                    self._bad(got)
                    continue
                omega, truth = got
            velocity = self._velocity(previous[0] if previous else None, i, following)
            previous = (i, t)
            yield Frame(i, t, image, camera, omega=omega, truth=truth, velocity=velocity)
        if camera is None:
            raise DataError(f"platform.path: {self.path}: no readable frame")

    def _bad(self, problem: str) -> None:
        """A bad frame: a DataError, or (``on_bad_frame: skip``) one warning line."""
        if not self._skip:
            raise DataError(problem)
        self.skipped += 1
        log.warning("%s; skipped (on_bad_frame: skip)", problem)

    def _fits(self, camera: CameraModel | None, image: Image, i: int, src: Path) -> bool:
        problem = size_change(camera, image.shape[1], image.shape[0])
        if problem is None:
            return True
        self._bad(f"{src}: frame {i}: {problem}")
        return False

    def _in_order(self, previous: tuple[int, float] | None, t: float, i: int, src: Path) -> bool:
        if previous is None or t > previous[1]:
            return True
        self._bad(
            f"{src}: frame {i}: timestamp {t} is not after frame {previous[0]}'s {previous[1]}"
        )
        return False

    def _velocity(self, previous: int | None, i: int, following: int | None) -> FloatArray | None:
        """With ``velocity_from_poses``: the mean velocity (camera frame) over the
        interval the flow spans, as :meth:`_pose_truth` takes its rates."""
        a, b = (previous, i) if previous is not None else (i, following)
        if not self.config.velocity_from_poses or self._poses is None or a is None or b is None:
            return None
        dt = self._time(b) - self._time(a)
        if not dt > 0 or not np.isfinite(self._poses[[a, b]]).all():
            return None
        return velocity(self._poses[a], self._poses[b], dt)

    def _pose_truth(
        self, previous: int | None, i: int, following: int | None
    ) -> tuple[FloatArray | None, Truth | None]:
        """Pose, forward speed and angular velocity (camera frame) from the poses;
        the rates are over the interval the tracker's flow spans (previous yielded
        frame to this one; the first frame uses the interval to the next)."""
        if self._poses is None or not np.isfinite(self._poses[i]).all():
            return None, None  # TUM: no motion capture at this frame's time
        R, p = self._poses[i][:, :3], self._poses[i][:, 3]
        omega = None
        v_fwd = None
        a, b = (previous, i) if previous is not None else (i, following)
        dt = self._time(b) - self._time(a) if a is not None and b is not None else 0.0
        known = a is not None and b is not None and np.isfinite(self._poses[[a, b]]).all()
        if known and a is not None and b is not None and dt > 0:  # else: one frame, out of order
            Ra, pa = self._poses[a][:, :3], self._poses[a][:, 3]
            Rb, pb = self._poses[b][:, :3], self._poses[b][:, 3]
            v_fwd = float((Ra.T @ (pb - pa))[2] / dt)
            if self.config.omega_from_poses:
                omega = rotation_vector(Ra.T @ Rb) / dt
        T = np.vstack([self._poses[i], [0, 0, 0, 1.0]])
        truth = Truth(
            x=float(p[2]),
            y=float(-p[0]),
            yaw=math.atan2(-R[0, 2], R[2, 2]),
            v_forward=v_fwd,
            T_world_cam=T,
        )
        return omega, truth

    # --- TUM RGB-D and EuRoC/ASL folders (.datasets) ---------------------------

    def _open_dataset(self) -> None:
        c = self.config
        rec = (open_tum if self.source == "tum" else open_euroc)(self.path, not self._skip)
        self._files, self._times, self._poses = rec.files, rec.times, rec.poses
        self._K = rec.intrinsics if c.camera is None else None
        self._rec = DatasetReplay(rec, c.distortion, c.undistort, c.camera or self._K, self.path)

    def _time(self, i: int) -> float:
        return float(self._times[i]) if self._times is not None else i / self.config.fps

    def _video_frames(self) -> Iterator[Frame]:
        c = self.config
        camera: CameraModel | None = None
        previous: tuple[int, float] | None = None
        with open_video(self.path, c.fps) as video:
            for i, grey in video.frames(c.stop, self._selected, self._bad):
                if not self._fits(camera, grey, i, self.path):
                    continue
                camera = camera or self._camera(grey.shape[1], grey.shape[0])
                if self._times is not None and i >= len(self._times):
                    raise DataError(
                        f"platform.timestamps: {len(self._times)} entries, but {self.path}"
                        f" has more frames; counts must match"
                    )
                t = float(self._times[i]) if self._times is not None else i / video.fps
                if not self._in_order(previous, t, i, self.path):
                    continue
                previous = (i, t)
                yield Frame(i, t, grey, camera)
        self._truncated(video)
        end = video.end
        if previous is None:
            if c.start >= end > 0:
                raise DataError(f"platform.start: {c.start} is past the last of {end} video frames")
            raise DataError(f"{self.path}: no readable frame in this video")
        if self._times is not None and c.stop is None and end != len(self._times):
            raise DataError(
                f"platform.timestamps: {len(self._times)} entries for {end} video frames;"
                " counts must match"
            )

    def _selected(self, i: int) -> bool:
        c = self.config
        return i >= c.start and (i - c.start) % c.stride == 0 and (c.stop is None or i < c.stop)

    def _truncated(self, video: VideoReader) -> None:
        """A video that ends well before its claimed frame count: an error, or (``on_bad_frame:
        skip``) one warning line and every selected frame it lost counted as skipped."""
        found = video.truncation(self.config.stop, self._selected)
        if found is None:
            return
        problem, missing = found
        if not self._skip:
            raise DataError(problem)
        self.skipped += missing
        log.warning("%s; %d frames skipped (on_bad_frame: skip)", problem, missing)

    def apply(self, command: Command) -> None:
        self.commands.append((len(self.commands), command.v, command.u))

    def facts(self) -> Mapping[str, Any]:
        return {
            **super().facts(),
            "source": self.source,
            "path": str(self.path),
            "frames_available": len(self._files) if self._files else None,
            "start": self.config.start,
            "stop": self.config.stop,
            "stride": self.config.stride,
            "has_timestamps": self._times is not None,
            "has_poses": self._poses is not None,
        }

    def metrics(self) -> Mapping[str, Any]:
        if self._skip:
            return {"commands_logged": len(self.commands), "frames_skipped": self.skipped}
        return {"commands_logged": len(self.commands)}


@hookimpl
def register_platforms(register: Register) -> None:
    register(ReplayPlatform)
