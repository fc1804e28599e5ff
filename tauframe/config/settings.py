"""Config models owned by the core (not by any plugin): ROI statistics, supervisor,
faults, and the static type of the validated pipeline config.

They are plain pydantic models with ``extra="forbid"`` so a misspelt key is an
error, and ``frozen=True`` so a running pipeline cannot change its own config.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Literal

from pydantic import BaseModel, Field, field_validator, model_validator

from tauframe.config.base import Strict
from tauframe.config.faults import (
    FAULT_NAMES,
    Blank,
    Blur,
    Duplicate,
    Exposure,
    FaultsConfig,
    FlowCorruption,
    FrameDrop,
    Jitter,
    Noise,
    Occlusion,
    Stall,
    Window,
)
from tauframe.config.gaze import GazeConfig
from tauframe.config.manoeuvre import Blind, Commit

#: the most tracks a re-detection may ask for: the count reaches the detector's C
#: int (ORB's nfeatures allocates for it), and 100 000 tracks is already minutes a frame
MAX_FEATURES = 100_000


class RoiStatistics(Strict):
    """How the features of one region become one tau value (mixed into every layout).

    The trimmed mean cuts floor(trim * n) values from each end and divides by the
    count it keeps (the reference divided by n: ~30 % low); a region with fewer than
    ``min_count`` features reads None, never a sentinel a law could take for a tau.
    """

    statistic: Literal["trimmed_mean", "median", "mean"] = "trimmed_mean"
    trim: float = Field(0.15, ge=0.0, lt=0.5, description="fraction cut from each end")
    min_count: int = Field(10, ge=1, description="fewer features than this: no value")
    estimator: Literal["statistic", "divergence", "radius_weighted", "flow_weighted"] = Field(
        "statistic",
        description="statistic: of the features' tau; divergence: 2 / div of a robust affine"
        " fit to the region's flow; *_weighted: the statistic weighted by |r| or flow speed",
    )
    estimator_rois: tuple[str, ...] | None = Field(
        None, description="the ROIs that use `estimator` (the rest: statistic); None: all"
    )

    def estimator_for(self, roi: str) -> str:
        """The estimator of ROI ``roi``: ``estimator`` if it is one of ``estimator_rois``."""
        if self.estimator_rois is None or roi in self.estimator_rois:
            return self.estimator
        return "statistic"


class Budget(Strict):
    """A feature budget for one image band, in normalised coordinates (0..1).

    The reference code asks a fixed number of features per band (250 in each outer
    band, 100 in the centre) so a richly textured side cannot take every feature and
    leave the other side's ROIs without a reading.
    """

    x0: float = Field(0.0, ge=0.0, le=1.0)
    x1: float = Field(1.0, ge=0.0, le=1.0)
    y0: float = Field(0.0, ge=0.0, le=1.0)
    y1: float = Field(1.0, ge=0.0, le=1.0)
    n: int = Field(
        gt=0, le=MAX_FEATURES, description="tracks wanted in this band after a re-detection"
    )

    @model_validator(mode="after")
    def _ordered(self) -> Budget:
        if not (self.x0 < self.x1 and self.y0 < self.y1):
            raise ValueError(
                f"band needs x0 < x1 and y0 < y1 (got x {self.x0}..{self.x1},"
                f" y {self.y0}..{self.y1})"
            )
        return self


class Redetect(Strict):
    """When to look for new features: live tracks below min_ratio of the last
    detection's count, or below min_tracks, whichever is larger.

    ``budgets`` (default: none, the whole image up to max_features) tops up each band
    to its own count through the detector's mask, so every detector honours them;
    max_features stays the cap on all live tracks, so their sum must not exceed it.
    """

    max_features: int = Field(
        500, gt=0, le=MAX_FEATURES, description="tracks wanted after a re-detection"
    )
    min_ratio: float = Field(0.7, ge=0.0, le=1.0)
    min_tracks: int = Field(150, ge=0)
    min_distance_px: float = Field(8.0, ge=0.0, description="keep new features off live tracks")
    budgets: list[Budget] | None = Field(
        None, min_length=1, description="per-band feature counts, normalised coordinates"
    )

    @model_validator(mode="after")
    def _budgets_fit(self) -> Redetect:
        total = sum(b.n for b in self.budgets or [])
        if total > self.max_features:
            raise ValueError(
                f"budgets ask for {total} features but max_features is {self.max_features};"
                " raise max_features or lower the budgets"
            )
        return self


class SenseAct(Strict):
    """Alternate straight sensing and turning, in seconds of the platform clock.

    While sensing the robot drives straight (u = 0) so that its flow is translational
    and its tau trustworthy; the leading ``discard`` fraction of each sense window is
    the transient of the previous turn and is left out of the window's average.
    ``steer: spread`` keeps the windows and decisions but turns on through them at
    u x act_s / (sense_s + act_s): the same heading change per cycle, continuously,
    for a camera the gaze stabilises through each window (``gaze.act_phase``).
    ``enabled: false`` steers on every frame instead (continuous control), which only
    makes sense when tau is derotated.
    """

    enabled: bool = True
    sense_s: float = Field(0.4, gt=0.0)
    act_s: float = Field(0.25, gt=0.0)
    discard: float = Field(0.25, ge=0.0, lt=1.0, description="leading fraction of sense ignored")
    act_until: Literal["time", "heading"] = Field(
        "heading",
        description="heading: an act phase lasts until the measured heading change"
        " reaches u x act_s (or max_act_s); time, or no measured yaw: act_s",
    )
    heading_tolerance: float = Field(
        0.75, gt=0.0, le=1.0, description="fraction of u x act_s that ends an act phase"
    )
    max_act_s: float = Field(1.5, gt=0.0, description="longest act phase (act_until: heading)")
    statistic: Literal["mean", "median"] = Field(
        "mean", description="how a ROI's frame values are combined over the sense window"
    )
    min_fraction: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="a ROI's window value needs a reading in at least this fraction of"
        " the window's frames (fewer: no reading; one frame's reading is mostly noise)",
    )
    window_s: float = Field(
        0.0,
        ge=0.0,
        description="enabled: false only: decide on the per-ROI median of the last"
        " window_s of readings (0: each frame's own; tauframe/core/window.py)",
    )
    steer: Literal["pulse", "spread"] = Field(
        "pulse",
        description="pulse: turn in the act phase, straight while sensing (the paper);"
        " spread: the act's turn (u x act_s) spread over the whole cycle, so the body"
        " never stops steering (needs a stabilised camera or derotation, docs/gaze.md)",
    )
    commit_steer: Literal["spread", "full", "pulse"] = Field(
        "spread",
        description="steer: spread only, a committed manoeuvre's turn: spread like any"
        " other; full: the law's u through the act phase and the next sense window;"
        " pulse: the law's u in the act phase, straight while sensing (a spread commit"
        " turns a lagging body too little to make the corner)",
    )

    @model_validator(mode="after")
    def _act_bounds(self) -> SenseAct:
        if self.max_act_s < self.act_s:
            raise ValueError(f"max_act_s ({self.max_act_s}) must be >= act_s ({self.act_s})")
        return self


class Classify(Strict):
    """Thresholds turning ROI readings into an environment class (docs/control.md).

    ``left`` and ``right`` list mirror-image ROIs in the same order (filled in from the
    layout nearest-the-centre first), because the imbalance cue compares left[i] with
    right[i]. The turn cues are independent: any one of them makes the class "turn".
    """

    left: list[str] | None = Field(None, description="ROIs on the left; default: by geometry")
    right: list[str] | None = Field(None, description="ROIs on the right; default: by geometry")
    centre: str | None = Field(None, description="ROI ahead; default: the one at the centre")
    turn_tau_s: float = Field(3.0, gt=0.0, description="central tau below this: turn ahead")
    turn_exit_tau_s: float | None = Field(
        None,
        gt=0.0,
        description="once turning, central tau must reach this to stop; default 2.5 x turn_tau_s",
    )
    imbalance: float | None = Field(
        None, gt=0.0, lt=1.0, description="|l - r| / (l + r) of a mirrored pair: turn ahead"
    )
    jump: float | None = Field(
        None, gt=0.0, description="relative change of a side ROI between decisions: turn ahead"
    )
    min_features: int = Field(0, ge=0, description="fewer features in all ROIs together: blind")
    approach_rate: float | None = Field(
        None,
        gt=0.0,
        le=2.0,
        description="both outer ROIs' taus fall at least this fast (s per s, speed"
        " normalised) between decisions, within approach_tau_s: wall ahead, turn",
    )
    approach_tau_s: float | None = Field(
        None, gt=0.0, description="both outer taus must be below this; default turn_tau_s"
    )
    fit_ahead: bool = Field(
        False,
        description="a wall the side ROIs' plane fits show running across the way,"
        " reached along the heading within the centre's threshold (turn_tau_s): turn,"
        " as if the centre read it (wallfit.crossing_time)",
    )
    flat: float | None = Field(
        None,
        gt=0.0,
        description="inner / outer tau of a side at most this (a frontal wall: equal"
        " taus), on both sides, within approach_tau_s: wall ahead, turn",
    )
    empty: float | None = Field(
        None,
        gt=0.0,
        lt=1.0,
        description="a side whose feature count falls below this fraction of its last"
        " count (from at least 2 x min_count) has opened: turn towards it",
    )
    slope_rad: float | None = Field(
        None,
        gt=0.0,
        lt=1.5,
        description="the outer ROIs' fitted walls converging ahead by at least this: a"
        " corner sharper than 90 degrees towards the wall that deviates more, if the other"
        " side is closed (direction.sloped_corner); null: off",
    )
    sharp_partial: bool = Field(
        False,
        description="read a corner sharper than 90 degrees (direction.sharp_corner) also"
        " with the centre ROI or the far side's outer ROI empty (a wall ahead or beside"
        " whose texture shows nothing there)",
    )
    wall_windows: int = Field(
        1,
        ge=1,
        description="wall_left / wall_right only after this many consecutive one-sided"
        " decisions of that side; until then corridor (a one-off one-sided window is noise)",
    )

    @property
    def ahead_tau_s(self) -> float:
        return self.approach_tau_s if self.approach_tau_s is not None else self.turn_tau_s

    @property
    def exit_tau_s(self) -> float:
        """The turn's exit threshold: the default covers slowing down by up to 2.5x."""
        return self.turn_exit_tau_s if self.turn_exit_tau_s is not None else 2.5 * self.turn_tau_s

    @model_validator(mode="after")
    def _hysteresis(self) -> Classify:
        if self.turn_exit_tau_s is not None and self.turn_exit_tau_s < self.turn_tau_s:
            raise ValueError(
                f"turn_exit_tau_s ({self.turn_exit_tau_s}) must be >= turn_tau_s"
                f" ({self.turn_tau_s}), or turning would stop before it started"
            )
        return self


class Rule(Strict):
    """Use controller ``use`` while the environment is ``when`` ("any": otherwise)."""

    when: Literal["any", "corridor", "wall_left", "wall_right", "turn", "blind"]
    use: str


class SupervisorConfig(Strict):
    redetect: Redetect = Field(default_factory=Redetect)
    sense_act: SenseAct = Field(default_factory=SenseAct)
    classify: Classify = Field(default_factory=Classify)
    rules: list[Rule] = Field(default_factory=list)
    dwell_s: float = Field(0.5, ge=0.0, description="minimum time a law stays selected")
    blind: Blind = Field(default_factory=Blind)
    commit: Commit = Field(default_factory=Commit)
    headway_s: float | None = Field(
        None,
        gt=0.0,
        description="speed limit: reach the nearest point last seen in no less than this",
    )
    unseen_speed: float | None = Field(
        None,
        ge=0.0,
        description="speed limit while a side (or the whole view) has no reading, and"
        " before the first decision: what is not seen is not known to be free",
    )

    @field_validator("blind", mode="before")
    @classmethod
    def _blind_shorthand(cls, value: Any) -> Any:
        """``blind: stop`` / ``blind: slow`` as shorthand for ``{action: ...}``."""
        return {"action": value} if isinstance(value, str) else value

    @model_validator(mode="after")
    def _unique_rules(self) -> SupervisorConfig:
        seen = [r.when for r in self.rules]
        dups = sorted({w for w in seen if seen.count(w) > 1})
        if dups:
            raise ValueError(f"more than one rule for {', '.join(dups)}")
        return self


class RunConfig(Strict):
    max_frames: int | None = Field(None, gt=0)
    flush_s: float = Field(1.0, gt=0.0, le=1.0, description="frames.csv flush interval")


class Intrinsics(Strict):
    """Pinhole intrinsics in a platform config (replay, rosbag, jackal), in pixels.
    Finite, positive focal lengths, a principal point not left of or above the image
    (that it is inside the image is checked at the first frame's size:
    :func:`tauframe.core.types.camera_for`)."""

    fx: float = Field(gt=0, allow_inf_nan=False)
    fy: float = Field(gt=0, allow_inf_nan=False)
    cx: float = Field(ge=0, allow_inf_nan=False)
    cy: float = Field(ge=0, allow_inf_nan=False)


# --- the validated pipeline ----------------------------------------------------------


class StageConfig(BaseModel):
    """Base of every validated stage section: the stage's own ``Config`` plus the
    ``type: Literal[name]`` tag the loader adds (:func:`tauframe.config.model.tagged_config`).

    ``type`` is declared for type checkers only: the tagged model adds the real
    field after the stage's own, so a saved config keeps its key order. No
    ``model_config`` here: the tagged model sets ``extra="forbid"`` and ``frozen``.
    """

    if TYPE_CHECKING:
        type: str


class RoiStageConfig(StageConfig, RoiStatistics):
    """A validated ``rois`` section: the layout's parameters and the ROI statistics."""


class PipelineConfig(Strict):
    """The static type of what :func:`tauframe.config.model.load` and ``validate``
    return. The model they validate with derives from this one and adds a field per
    stage section, typed as the union of the registered stages' tagged configs (it
    depends on the installed plugins, so it is built at run time); those sections
    are declared here for type checkers only. Validation refuses a registry that
    lacks a kind, so a validated config has every section.
    """

    version: Literal[1] = 1
    seed: int = Field(0, ge=0)
    run: RunConfig = Field(default_factory=RunConfig)
    supervisor: SupervisorConfig = Field(default_factory=SupervisorConfig)
    faults: FaultsConfig = Field(default_factory=FaultsConfig)
    gaze: GazeConfig = Field(default_factory=GazeConfig)

    if TYPE_CHECKING:
        platform: StageConfig
        detector: StageConfig
        flow: StageConfig
        tau: StageConfig
        rois: RoiStageConfig
        controllers: Mapping[str, StageConfig]


__all__ = [
    "FAULT_NAMES",
    "MAX_FEATURES",
    "Blank",
    "Blind",
    "Blur",
    "Budget",
    "Classify",
    "Commit",
    "Duplicate",
    "Exposure",
    "FaultsConfig",
    "FlowCorruption",
    "FrameDrop",
    "GazeConfig",
    "Intrinsics",
    "Jitter",
    "Noise",
    "Occlusion",
    "PipelineConfig",
    "Redetect",
    "RoiStageConfig",
    "RoiStatistics",
    "Rule",
    "RunConfig",
    "SenseAct",
    "StageConfig",
    "Stall",
    "Strict",
    "SupervisorConfig",
    "Window",
]
