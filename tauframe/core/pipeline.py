"""Building the stages from a validated config, and the per-frame loop.

The loop is the whole method in six lines: platform -> tracker -> tau -> ROIs ->
supervisor -> platform. Logging, progress and plots observe it through a listener;
none of them lives in a stage.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, replace

from tauframe.config.settings import PipelineConfig, RoiStatistics, SupervisorConfig
from tauframe.core.faults import Faults
from tauframe.core.gaze import Gaze, GazeState
from tauframe.core.roistats import read_rois
from tauframe.core.stages import Controller, Platform, RoiLayout, TauEstimator
from tauframe.core.supervisor import Decision, Supervisor
from tauframe.core.tracker import Tracker
from tauframe.core.types import Flow, Frame, Readings, Roi, RoiReading, TauField
from tauframe.errors import ConfigError
from tauframe.extend.registry import Registry


@dataclass(frozen=True)
class FrameResult:
    frame: Frame
    flow: Flow
    n_tracks: int
    redetected: bool
    tau: TauField
    regions: list[Roi]
    readings: dict[str, RoiReading]
    decision: Decision
    perception_ms: float
    gaze: GazeState | None = None  # with a gaze section: what the camera's pan did


Listener = Callable[[FrameResult], None]


@dataclass(frozen=True)
class Perception:
    flow: Flow
    redetected: bool
    tau: TauField
    regions: list[Roi]
    readings: dict[str, RoiReading]


def sides_of(regions: list[Roi], width: int) -> tuple[list[str], list[str], str | None]:
    """Left, right and central ROIs by where each region's centre lies in the image,
    so any layout classifies without the user naming its regions twice."""
    left = [r.name for r in regions if (r.x0 + r.x1) / 2 < 0.45 * width]
    right = [r.name for r in regions if (r.x0 + r.x1) / 2 > 0.55 * width]
    middle = [r for r in regions if r.x0 <= width / 2 < r.x1 and r.name not in left + right]
    centre = min(middle, key=lambda r: r.x1 - r.x0).name if middle else None
    return left, right, centre


def check_references(
    sup: SupervisorConfig,
    layout: RoiLayout,
    controllers: Mapping[str, Controller],
    source: str,
    estimator_rois: tuple[str, ...] | None = None,
) -> SupervisorConfig:
    """Cross-section references, which no single section's model can check; returns the
    supervisor config with the classifier's ROI sides filled in from the layout."""
    problems: list[str] = []
    if not controllers:
        problems.append(f"{source}: controllers: at least one controller is needed")
    regions = layout.regions(640, 480)
    names = [r.name for r in regions]
    if not names:
        problems.append(f"{source}: rois: the layout defines no region")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        problems.append(f"{source}: rois: duplicate ROI names {', '.join(dup)}")
    for cname, ctrl in controllers.items():
        for roi in sorted(ctrl.rois() - set(names)):
            problems.append(
                f"{source}: controllers.{cname}: ROI {roi!r} is not in the layout"
                f" (ROIs: {', '.join(names)})"
            )
    for i, rule in enumerate(sup.rules):
        if rule.use not in controllers:
            problems.append(
                f"{source}: supervisor.rules.{i}.use: no controller named {rule.use!r}"
                f" (controllers: {', '.join(controllers)})"
            )
    for roi in sorted(set(estimator_rois or ()) - set(names)):
        problems.append(
            f"{source}: rois.estimator_rois: ROI {roi!r} is not in the layout"
            f" (ROIs: {', '.join(names)})"
        )
    cl = sup.classify
    for field in ("left", "right", "centre"):
        value = getattr(cl, field)
        for roi in [value] if isinstance(value, str) else value or []:
            if roi not in names:
                problems.append(
                    f"{source}: supervisor.classify.{field}: ROI {roi!r} is not in"
                    f" the layout (ROIs: {', '.join(names)})"
                )
    if problems:
        raise ConfigError(problems)
    left, right, centre = sides_of(regions, 640)
    # nearest the image centre first on both sides, so left[i] mirrors right[i]
    # (the classifier's imbalance cue compares them pairwise)
    mid = {r.name: (r.x0 + r.x1) / 2 for r in regions}
    left = sorted(left, key=lambda n: -mid[n])
    right = sorted(right, key=lambda n: mid[n])
    filled = cl.model_copy(
        update={
            "left": cl.left if cl.left is not None else left,
            "right": cl.right if cl.right is not None else right,
            "centre": cl.centre if cl.centre is not None else centre,
        }
    )
    return sup.model_copy(update={"classify": filled})


@contextmanager
def _located(source: str) -> Iterator[None]:
    """A platform's own config checks name the field (``platform.world.width_m``) but
    cannot know the file: prefix those lines with the config's source."""
    try:
        yield
    except ConfigError as exc:
        lines = [f"{source}: {x}" if x.startswith("platform.") else x for x in exc.problems]
        if lines == exc.problems:
            raise
        raise ConfigError(lines) from exc


class Pipeline:
    def __init__(self, config: PipelineConfig, registry: Registry, source: str = "config") -> None:
        self.config = c = config
        self.registry = registry  # which plugin provides each stage (a failure names it)
        self.layout: RoiLayout = registry.build("rois", c.rois)
        self.controllers: dict[str, Controller] = {
            name: registry.build("controller", cc) for name, cc in c.controllers.items()
        }
        self._source = source
        supervisor_cfg = check_references(
            c.supervisor, self.layout, self.controllers, source, c.rois.estimator_rois
        )
        self.supervisor = Supervisor(supervisor_cfg, self.controllers)
        self.tau: TauEstimator = registry.build("tau", c.tau)
        self.stats: RoiStatistics = c.rois
        # injected faults (none by default) wrap the flow stage and the platform
        self.faults = Faults(c.faults, c.seed)
        self.tracker = Tracker(
            registry.build("detector", c.detector),
            self.faults.wrap_flow(registry.build("flow", c.flow)),
            c.supervisor.redetect,
        )
        self._regions: dict[tuple[int, int], list[Roi]] = {}
        # optional: a tau stage that needs the whole frame (an oracle reading the
        # simulator's truth) says so by having observe(frame); see stages.TauEstimator
        self._observe: Callable[[Frame], None] | None = getattr(self.tau, "observe", None)
        # last: a platform may open files or devices, which a config error should not
        with _located(source):
            platform = registry.build("platform", c.platform)
        self.platform: Platform = self.faults.wrap_platform(platform)

    @staticmethod
    def check_only(config: PipelineConfig, registry: Registry, source: str = "config") -> None:
        """The cross-section checks of a full build, without opening the platform."""
        layout = registry.build("rois", config.rois)
        ctrls = {n: registry.build("controller", cc) for n, cc in config.controllers.items()}
        check_references(config.supervisor, layout, ctrls, source, config.rois.estimator_rois)
        # a platform may check what its config names (a world file) without opening
        # anything: an optional classmethod ``check(config)`` raising a UserError
        check = getattr(registry.get("platform", config.platform.type).cls, "check", None)
        if callable(check):
            with _located(source):
                check(config.platform)

    def regions(self, width: int, height: int) -> list[Roi]:
        """The layout at this image size (computed once per size). Validation checked
        the layout's names at 640x480; a layout whose names change with the size would
        leave controllers reading regions that do not exist, so that is an error."""
        key = (width, height)
        if key not in self._regions:
            regions = self.layout.regions(width, height)
            names = sorted(r.name for r in regions)
            expected = sorted(r.name for r in self.layout.regions(640, 480))
            if names != expected:
                raise ConfigError(
                    [
                        f"{self._source}: rois: at {width}x{height} the layout gives ROIs"
                        f" {', '.join(names)}, not the validated {', '.join(expected)}"
                    ]
                )
            self._regions[key] = regions
        return self._regions[key]

    def perceive(self, frame: Frame) -> Perception:
        """Tracker -> tau -> ROI readings for one frame: the perception half of the loop,
        shared with ``tauframe bench`` so the benchmark measures exactly this code."""
        flow, redetected = self.tracker.step(frame)
        if self._observe is not None:
            self._observe(frame)
        field = self.tau.estimate(flow, frame.camera, frame.omega)
        regions = self.regions(frame.camera.width, frame.camera.height)
        readings = read_rois(field, regions, self.stats, frame.camera)
        return Perception(flow, redetected, field, regions, readings)

    def _gaze(self) -> Gaze | None:
        """The gaze, if the config enables one; a platform without a pan joint is a
        config error (one line), not a camera that silently never moves."""
        if not self.config.gaze.enabled:
            return None
        if not getattr(self.platform, "pan_joint", False):
            raise ConfigError(
                [
                    f"{self._source}: gaze.enabled: the platform has no camera pan joint"
                    " (pybullet: set platform.camera.pan.enabled: true)"
                ]
            )
        return Gaze(self.config.gaze)

    def _gazed(
        self,
        frame: Frame,
        readings: Readings,
        gaze: Gaze,
        held: Decision | None,
        platform: Platform,
    ) -> tuple[Decision, Decision, GazeState]:
        """One frame's decision with a gaze: the supervisor's (held over the frames whose
        flow saw the camera recentre, as sense/act discards, but with the measured
        heading kept, which committed turns close on), then the command the gaze bends
        it to, with the pan aimed first: a robot that moves on its velocity command has
        the camera's for the same interval."""
        discard = gaze.observe(frame.t, frame.motion)
        self.supervisor.camera_pan = gaze.pan
        if discard and held is not None:
            self.supervisor.heading.update(frame.t, frame.motion)
            decision = held
        else:
            decision = self.supervisor.step(frame.t, readings, frame.motion)
        env = decision.env
        steered = replace(decision, command=gaze.steer(decision.command, env))
        pan = gaze.pan
        aim, mode = gaze.aim(frame.t, steered.command, frame.motion, env)
        aim_camera = getattr(platform, "aim", None)  # the joint _gaze checked
        if callable(aim_camera):
            aim_camera(aim)
        return decision, steered, GazeState(pan, aim.rate, mode, discard)

    def run(self, listener: Listener | None = None, max_frames: int | None = None) -> int:
        """Run until the platform ends (or max_frames); returns the frames processed."""
        n = 0
        gaze = self._gaze()
        held: Decision | None = None
        with self.platform as platform:
            for frame in platform.frames():
                start = time.perf_counter()
                p = self.perceive(frame)
                ms = (time.perf_counter() - start) * 1e3
                if gaze is None:
                    decision = self.supervisor.step(frame.t, p.readings, frame.motion)
                    gaze_state = None
                else:
                    held, decision, gaze_state = self._gazed(
                        frame, p.readings, gaze, held, platform
                    )
                platform.apply(decision.command)
                if listener is not None:
                    listener(
                        FrameResult(
                            frame,
                            p.flow,
                            len(self.tracker.tracks),
                            p.redetected,
                            p.tau,
                            p.regions,
                            p.readings,
                            decision,
                            ms,
                            gaze_state,
                        )
                    )
                n += 1
                if max_frames is not None and n >= max_frames:
                    break
        return n
