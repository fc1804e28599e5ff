"""Tau balancing: u = sum over ROI pairs of k * (tau_left - tau_right).

Sign convention (used by every tauframe controller, docs/control.md): u > 0 turns
left (counter-clockwise seen from above). A robot nearer the left wall sees the left
wall's features sooner (smaller tau_left), so u < 0 and it turns right, away from
the wall. Pairs with a missing reading are skipped, not treated as zero: a zero would
read as "the wall is here" and steer hard towards the other side.

The paper's law u = kf (tau_fl - tau_fr) + km (tau_l - tau_r) is the default, written
``kf``/``km`` with the ROI names in ``far``/``mid``; ``pairs`` replaces all four for
any other layout (two ROIs, four, six, ...).

``tau_from: plane`` and ``align_k`` split the law's two jobs (docs/control.md): a
ROI's tau mixes the wall's distance with the heading, so the pairs hold both at once,
and the distance's mode is the slow one (4.8 s in navigate.yaml's corridor); with the
taus taken parallel to their walls the pairs see the offset only, and the walls'
vanishing bearing turns the robot parallel to them. Measured in navigate.yaml, the
fits' noise cost more than the faster settling gained, so both are off there.
``fallback_ratio`` keeps the law steering when no pair is complete (``unpaired``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from tauframe.core.supervisor import usable
from tauframe.core.types import Command, ControlState, Readings
from tauframe.core.wallfit import heading_error, level
from tauframe.extend.hookspecs import Register, hookimpl


class Pair(BaseModel):
    """``k * (tau[left] - tau[right])``: ``left`` is the ROI on the left of the image."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    left: str
    right: str
    k: float


def pair_sum(pairs: Sequence[Pair], readings: Readings, plane: bool = False) -> float:
    """The law's sum; ``plane``: each ROI's tau with the heading taken out where its
    plane fit is of its own side's wall (``wallfit.level``)."""
    u = 0.0
    for pair in pairs:
        left, right = pair_taus(pair, readings, plane)
        if left is not None and right is not None:
            u += pair.k * (left - right)
    return u


def pair_taus(pair: Pair, readings: Readings, plane: bool) -> tuple[float | None, float | None]:
    """A pair's (left, right) taus as the law reads them: ``plane`` levels each by its
    own side's wall fit, else the ROI's reading."""
    if plane:
        return level(readings, pair.left, 1.0), level(readings, pair.right, -1.0)
    return usable(readings, pair.left), usable(readings, pair.right)


def side_tau(
    get: Callable[[str], float | None], outer: str, inner: str | None, ratio: float
) -> float | None:
    """A side's tau at its outer ROI: ``get(outer)``, else ``get(inner) / ratio`` (for
    a wall parallel to the heading the inner ROI reads ``ratio`` times the outer one's
    tau). Shared by the balancing law's ``fallback_ratio`` and ``single_wall``'s
    ``fallback``."""
    value = get(outer)
    if value is not None or inner is None:
        return value
    other = get(inner)
    return None if other is None else other / ratio


def saturate(u: float, limit: float) -> float:
    return max(-limit, min(limit, u)) if math.isfinite(u) else 0.0


#: The paper's law. The reference code's gains (kp_e = 0.2 outer, kp = 0.1 inner) were
#: tuned for 1 m/s with act phases of a few hundredths of a second; under the default
#: 0.4 s / 0.25 s sense/act they weave in corridors wider than 1.6 m at 0.5 m/s (3.1 m
#: at 1 m/s). These are stable up to 7.4 m at 0.5 m/s and beyond 12 m at 1 m/s (paper
#: ROIs, 70 degree camera; ``tauframe analyze``, docs/control.md).
SHORTHAND_DEFAULTS: dict[str, Any] = {"kf": 0.1, "km": 0.01, "far": ("fl", "fr"), "mid": ("l", "r")}


class TauBalancingConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    v: float = Field(0.5, ge=0.0, description="forward speed, m/s")
    max_u: float = Field(1.0, gt=0.0, description="turn-rate saturation, rad/s")
    kf: float | None = Field(None, description="far (outer) pair gain, rad/s per s; default 0.1")
    km: float | None = Field(None, description="mid (inner) pair gain, rad/s per s; default 0.01")
    far: tuple[str, str] | None = Field(None, description="[left, right] outer ROIs; [fl, fr]")
    mid: tuple[str, str] | None = Field(None, description="[left, right] inner ROIs; [l, r]")
    pairs: list[Pair] | None = Field(
        None, min_length=1, description="explicit pairs; replaces kf, km, far and mid"
    )
    tau_from: Literal["reading", "plane"] = Field(
        "reading",
        description="'plane': each ROI's tau as it would read parallel to its wall (its"
        " plane fit), so the pairs balance distances and not part heading",
    )
    align_k: float = Field(
        0.0,
        ge=0.0,
        description="rad/s per rad of the corridor's vanishing bearing (the walls' plane"
        " fits), added to u; 0: off",
    )
    fallback_ratio: float | None = Field(
        None,
        gt=0.0,
        description="with two pairs, outer first: when neither pair has both readings but"
        " each side has one, balance the sides' outer taus, an inner one divided by this"
        " (tan of the outer ROI's angle over the inner's: 2.26 for paper5); None: off",
    )

    unseen_max_u: float | None = Field(
        None,
        ge=0.0,
        description="the largest turn towards a side whose outer ROI (the first pair's)"
        " has no reading, rad/s: a wall with no features is not known to be far; None: off",
    )
    unseen_recent_s: float | None = Field(
        None,
        gt=0.0,
        description="unseen_max_u only for a side whose outer ROI has read within this many"
        " seconds (of the law's decisions): a wall gone bare, not a side that never had"
        " one; None: every unread side",
    )
    near_ratio: float | None = Field(
        None,
        gt=1.0,
        description="when the outer pair (the first) reads one side this many times nearer"
        " than the other, the other pairs may not turn towards it: u is the outer pair's"
        " alone; None: off",
    )

    @model_validator(mode="before")
    @classmethod
    def _shorthand_defaults(cls, data: Any) -> Any:
        """Fill the paper's law in unless ``pairs`` is given, so a resolved config shows
        the gains in use and still loads again."""
        if isinstance(data, dict) and data.get("pairs") is None:
            return {**SHORTHAND_DEFAULTS, **{k: v for k, v in data.items() if v is not None}}
        return data

    @model_validator(mode="after")
    def _one_form(self) -> TauBalancingConfig:
        if self.pairs is not None:
            mixed = [k for k in SHORTHAND_DEFAULTS if getattr(self, k) is not None]
            if mixed:
                raise ValueError(f"give either pairs or {'/'.join(mixed)}, not both")
        elif not self.resolved_pairs():
            raise ValueError("no ROI pair with a nonzero gain: set kf or km, or give pairs")
        return self

    def resolved_pairs(self) -> list[Pair]:
        """The law as a list of pairs. Zero-gain pairs are dropped (their ROIs are not
        required of the layout), so a 2-ROI layout may write ``far: [a, b], km: 0``."""
        if self.pairs is not None:
            return list(self.pairs)
        out = []
        for names, k in ((self.far, self.kf), (self.mid, self.km)):
            if names is not None and k:
                out.append(Pair(left=names[0], right=names[1], k=k))
        return out


class TauBalancing:
    name: ClassVar[str] = "tau_balancing"
    Config: ClassVar[type[BaseModel]] = TauBalancingConfig

    def __init__(self, config: TauBalancingConfig) -> None:
        self.config = config
        self.pairs = config.resolved_pairs()
        #: when each side's outer ROI last read, for ``unseen_recent_s``
        self._read_at = {1.0: -math.inf, -1.0: -math.inf}

    def rois(self) -> set[str]:
        return {n for p in self.pairs for n in (p.left, p.right)}

    def unpaired(self, readings: Readings) -> float | None:
        """``fallback_ratio``: k_outer (left - right) over the sides' outer taus, an
        inner tau scaled to the outer ROI's angle where the outer one has none; None
        unless both pairs are incomplete and each side reads. Why: with no complete
        pair the sum is 0 and the robot drives straight on, and on sparse walls that
        was often the case with one side's inner ROI reading a near wall (S,
        realistic, seed 6104: ``l`` 1.3 s, only ``fr`` on the right, u = 0 into the
        left wall)."""
        # the pairs are taken outer first, as navigate.yaml and the shorthand (far,
        # mid) write them; written inner first, the outer tau would be divided instead
        ratio = self.config.fallback_ratio
        if ratio is None or len(self.pairs) != 2:
            return None
        outer, inner = self.pairs
        if any(usable(readings, p.left) is not None and usable(readings, p.right) is not None
               for p in self.pairs):  # fmt: skip
            return None
        plane = self.config.tau_from == "plane"

        def get(side: float) -> Callable[[str], float | None]:
            return (
                (lambda n: level(readings, n, side)) if plane else (lambda n: usable(readings, n))
            )

        left = side_tau(get(1.0), outer.left, inner.left, ratio)
        right = side_tau(get(-1.0), outer.right, inner.right, ratio)
        if left is None or right is None:
            return None
        return outer.k * (left - right)

    def command(self, readings: Readings, state: ControlState) -> Command:
        c = self.config
        u = pair_sum(self.pairs, readings, c.tau_from == "plane")
        u = self.outer_near(u, readings)
        cross = self.unpaired(readings)
        if cross is not None:
            u = cross
        if c.align_k > 0.0:
            bearing = heading_error(readings)
            if bearing is not None:
                u += c.align_k * bearing
        u = self.towards_unseen(u, readings, state.t)
        return Command(c.v, saturate(u, c.max_u), self.name, state.phase)

    def outer_near(self, u: float, readings: Readings) -> float:
        """``near_ratio``: the outer pair's u alone when it reads one side ``near_ratio``
        times nearer and the whole sum turns towards that side. Why: the outer ROIs look
        at the walls beside the robot and the inner ones further on, where a wall ends;
        approaching a bend's inner corner the inner ROI on that side looks past the
        corner (``l`` 9-110 s against ``fl`` 1.6 s, 45 degree L, bernoulli), its tau
        outweighs the outer pair's, and the law turned into the corner it was 0.8 m
        from. The inner pair keeps its say until the outer ROI, beside the corner, sees
        the opening too."""
        ratio = self.config.near_ratio
        if ratio is None or len(self.pairs) < 2:
            return u
        outer = self.pairs[0]
        left, right = pair_taus(outer, readings, self.config.tau_from == "plane")
        if left is None or right is None:
            return u
        if (u > 0.0 and left * ratio < right) or (u < 0.0 and right * ratio < left):
            return outer.k * (left - right)
        return u

    def towards_unseen(self, u: float, readings: Readings, t: float) -> float:
        """``unseen_max_u``: u no larger than that towards a side whose outer ROI reads
        nothing. Why: the pairs steer towards the side that reads farther, and an inner
        ROI looking past a bare wall reads far; at a 45 degree L on sparse walls the
        law turned left 1-2 m before the inner corner at u = 0.3-0.6 with ``fl``
        empty and cut the corner (18 of the quick form's 144 45-degree runs)."""
        limit = self.config.unseen_max_u
        if limit is None:  # the config ensures at least one pair
            return u
        outer = self.pairs[0]
        unread = {
            1.0: usable(readings, outer.left) is None,
            -1.0: usable(readings, outer.right) is None,
        }
        for side, bare in unread.items():
            if not bare:
                self._read_at[side] = t
        if u > limit and self._bare(unread[1.0], 1.0, t):
            return limit
        if u < -limit and self._bare(unread[-1.0], -1.0, t):
            return -limit
        return u

    def _bare(self, unread: bool, side: float, t: float) -> bool:
        """``unseen_recent_s``: a side unread now counts only if it read lately. Why: a
        single wall's open side never reads, and there the cap held the law's turn away
        from the one wall (u 1.0 -> 0.2) and lost 5 of the single wall on the right's 72
        runs; at the 45 degree L, ``fl`` had read its wall 1-5 s before going bare."""
        recent = self.config.unseen_recent_s
        return unread and (recent is None or t - self._read_at[side] <= recent)


@hookimpl
def register_controllers(register: Register) -> None:
    register(TauBalancing)
