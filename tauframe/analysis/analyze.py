"""``tauframe analyze``: what the corridor model says about each controller's gains.

Before anything runs, a user wants to know whether a law will centre the robot, how
fast, and whether it will weave. This puts each configured controller into the
Eulerian corridor model of :mod:`tauframe.analysis.theory` — the ROIs' viewing angles from the
camera intrinsics and the layout, each ROI reading the tau of the wall it sees — and
linearises it at its rest point. The law itself is the configured controller object,
not a re-typed formula, so what is analysed is what will run (third-party laws
included); the closed forms are printed next to it as a check where they apply.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tauframe.analysis import theory
from tauframe.core.types import CameraModel, ControlState, Roi, RoiReading
from tauframe.errors import UserError

DEFAULT_HFOV_DEG = 60.0
DEFAULT_WIDTH = 640
DEFAULT_HALF_WIDTH = 1.0


@dataclass(frozen=True)
class AnalyzeOptions:
    """The model's inputs besides the config; None: from the config, else the default."""

    half_width: float | None = None  # corridor half-width, m
    hfov_deg: float | None = None
    width: int | None = None  # image width, px
    columns: int = 1  # image columns averaged per ROI (1: its centre, the paper's model)


# --- what the config says about the camera and the corridor ----------------------------


def _number(sources: list[Any], *names: str) -> float | None:
    for source in sources:
        for name in names:
            value = getattr(source, name, None)
            if isinstance(value, int | float) and not isinstance(value, bool):
                return float(value)
    return None


def camera_of(platform: Any, hfov_deg: float | None, width: int | None) -> tuple[CameraModel, str]:
    """Intrinsics from the command line, else the platform config (a ``camera``
    section first, then the platform's own fields), else 60 degrees and 640 px."""
    sources = [s for s in (getattr(platform, "camera", None), platform) if s is not None]
    kind = getattr(platform, "type", "platform")
    fx, cx = _number(sources, "fx"), _number(sources, "cx")
    if hfov_deg is None and fx is not None and cx is not None:
        fy, cy = _number(sources, "fy") or fx, _number(sources, "cy") or 0.75 * cx
        w = width or round(2 * cx)
        return CameraModel(fx, fy, cx, cy, w, round(2 * cy)), f"{kind} intrinsics fx, cx"
    found: list[str] = []
    if hfov_deg is not None:
        hfov, found = hfov_deg, ["--hfov-deg"]
    elif (deg := _number(sources, "hfov_deg")) is not None:
        hfov, found = deg, [f"{kind} hfov_deg"]
    elif (rad := _number(sources, "hfov_rad")) is not None:
        hfov, found = math.degrees(rad), [f"{kind} hfov_rad"]
    else:
        hfov, found = DEFAULT_HFOV_DEG, [f"default hfov {DEFAULT_HFOV_DEG:g} deg"]
    if width is not None:
        w, found = width, [*found, "--width"]
    elif (pw := _number(sources, "width")) is not None:
        w, found = round(pw), [*found, f"{kind} width"]
    else:
        w, found = DEFAULT_WIDTH, [*found, f"default width {DEFAULT_WIDTH}"]
    h = _number(sources, "height")
    height = round(h) if h is not None else round(0.75 * w)
    return CameraModel.from_hfov(w, height, math.radians(hfov)), ", ".join(found)


def half_width_of(platform: Any, given: float | None) -> tuple[float, str]:
    if given is not None:
        return given, "--half-width"
    world = getattr(platform, "world", None)
    width = _number([world] if world is not None else [], "width_m")
    if width is not None:
        return width / 2.0, f"{getattr(platform, 'type', 'platform')} world width_m / 2"
    return DEFAULT_HALF_WIDTH, f"default {DEFAULT_HALF_WIDTH:g} m"


def roi_angles(regions: list[Roi], camera: CameraModel, columns: int) -> dict[str, list[float]]:
    """Viewing angles (rad, + left) of ``columns`` equally spaced columns per ROI."""
    out = {}
    for r in regions:
        xs = r.x0 + (np.arange(columns) + 0.5) * (r.x1 - r.x0) / columns
        out[r.name] = [theory.viewing_angle(float(x), camera) for x in xs]
    return out


# --- one controller ----------------------------------------------------------------------


def _pairs(values: tuple[complex, ...] | list[complex]) -> list[list[float]]:
    return [[float(e.real), float(e.imag)] for e in values]


def _verdict(lin: theory.Linearisation) -> dict[str, Any]:
    return {
        "eigenvalues": _pairs(lin.eigenvalues),
        "stable": lin.stable,
        "oscillatory": lin.oscillatory,
        "damping_ratio": lin.damping_ratio,
        "natural_frequency_rad_s": lin.natural_frequency,
        "period_s": lin.period_s,
        "time_constant_s": lin.time_constant_s,
    }


def _closed_form(
    ctrl: Any, angles: dict[str, list[float]], half_width: float, v: float, columns: int
) -> list[complex] | None:
    """The theory's closed form where it applies: mirrored balancing pairs or a single
    wall, modelled by one column per ROI."""
    if columns != 1:
        return None
    pairs = getattr(ctrl, "pairs", None)
    if getattr(ctrl, "name", "") == "tau_balancing" and pairs:
        mirrored = all(
            abs(angles[p.left][0] + angles[p.right][0]) < 1e-9 and angles[p.left][0] > 0
            for p in pairs
        )
        if mirrored:
            ka = [(p.k, angles[p.left][0]) for p in pairs]
            cfg = ctrl.config
            align = float(getattr(cfg, "align_k", 0.0))
            free = getattr(cfg, "tau_from", "reading") == "plane"
            return list(theory.pairs_eigenvalues(ka, half_width, v, align, free))
    if getattr(ctrl, "name", "") == "single_wall" and getattr(ctrl, "c", None) is not None:
        cfg = ctrl.config
        align = float(getattr(cfg, "align_k", 0.0))
        free = getattr(cfg, "tau_from", "reading") == "plane"
        return list(theory.single_wall_eigenvalues(cfg.k, ctrl.c, angles[cfg.roi][0], align, free))
    return None


def analyse(
    cls: type[Any],
    cfg: Any,
    angles: dict[str, list[float]],
    half_width: float,
    sense_act: tuple[float, float, float] | None,
    columns: int = 1,
) -> dict[str, Any]:
    """The linearised corridor model of one configured controller: continuous, and
    sampled by the sense/act cycle ``(sense_s, act_s, discard)`` when that is on."""
    out: dict[str, Any] = {"type": cls.name, "analysed": False, "eigenvalues": []}
    out["oscillatory"] = None
    skip = getattr(cls, "analysis_skip", None)
    v = getattr(cfg, "v", None)
    if skip:
        return {**out, "reason": str(skip)}
    if not isinstance(v, int | float) or v <= 0:
        return {**out, "reason": "no forward speed v > 0 in its config"}
    v = float(v)
    ctrl = cls(cfg)
    state = ControlState(t=0.0, phase="act", extras={"selected_at": 0.0})

    def readings(y: float, theta: float) -> dict[str, RoiReading]:
        seen = {}
        for name, a in angles.items():
            tau = theory.roi_tau(a, y, theta, half_width, v)
            ok = math.isfinite(tau) and tau > 0
            wall = theory.roi_wall(a, y, theta, half_width, v) if ok else None
            seen[name] = RoiReading(name, tau if ok else None, 100 if ok else 0, wall)
        return seen

    def steer(y: float, theta: float) -> float:
        return float(ctrl.command(readings(y, theta), state).u)

    steer(0.0, 0.0)  # the first reading: where a law with c: auto takes its set point
    y_rest = theory.find_rest(steer, half_width)
    if y_rest is None:
        return {**out, "v": v, "reason": "no rest point inside the corridor (|y| < R)"}
    rest = np.array([y_rest, 0.0])
    field = theory.corridor_field(steer, v)
    jac = theory.numerical_jacobian(field, rest, np.array([1e-6 * half_width, 1e-6]))
    lin = theory.linearise(jac, rest)
    closed = _closed_form(ctrl, angles, half_width, v, columns)
    result = {
        **out,
        "analysed": True,
        "v": v,
        "rest_point": {"y_m": float(y_rest), "theta_rad": 0.0},
        "jacobian": jac.tolist(),
        **_verdict(lin),
        "closed_form_eigenvalues": _pairs(closed) if closed is not None else None,
        "sense_act": None,
    }
    if getattr(ctrl, "c", None) is not None:
        result["c_s"] = float(ctrl.c)
    if sense_act is not None:
        sense_s, act_s, discard = sense_act
        step = theory.sense_act_map(jac, sense_s, act_s, discard)
        period = sense_s + act_s
        sampled = theory.Linearisation(rest, step, theory.sampled_eigenvalues(step, period))
        result["sense_act"] = {
            "cycle_s": period,
            "multipliers": _pairs([complex(m) for m in np.linalg.eigvals(step)]),
            **_verdict(sampled),
        }
    return result


# --- the command -------------------------------------------------------------------------


def report(config_path: Path, sets: Sequence[str], opts: AnalyzeOptions) -> dict[str, Any]:
    """The analysis of every controller of the config (what ``--json`` prints)."""
    from tauframe.config.model import load
    from tauframe.core.pipeline import Pipeline
    from tauframe.extend import manager

    if opts.half_width is not None and not opts.half_width > 0:
        raise UserError(f"--half-width: must be > 0 m (got {opts.half_width})")
    if opts.hfov_deg is not None and not 0 < opts.hfov_deg < 180:
        raise UserError(f"--hfov-deg: must be between 0 and 180 (got {opts.hfov_deg})")
    if opts.width is not None and opts.width < 2:
        raise UserError(f"--width: must be at least 2 px (got {opts.width})")
    if opts.columns < 1:
        raise UserError(f"--columns: must be at least 1 (got {opts.columns})")
    registry = manager.load_registry()
    config = load(config_path, registry, sets)
    Pipeline.check_only(config, registry, str(config_path))
    camera, cam_source = camera_of(config.platform, opts.hfov_deg, opts.width)
    half_width, hw_source = half_width_of(config.platform, opts.half_width)
    layout = registry.build("rois", config.rois)
    angles = roi_angles(layout.regions(camera.width, camera.height), camera, opts.columns)
    sa = config.supervisor.sense_act
    cycle = (sa.sense_s, sa.act_s, sa.discard) if sa.enabled else None
    controllers = {
        name: analyse(
            registry.get("controller", cc.type).cls, cc, angles, half_width, cycle, opts.columns
        )
        for name, cc in config.controllers.items()
    }
    return {
        "config": str(config_path),
        "camera": {
            "width": camera.width,
            "height": camera.height,
            "fx": camera.fx,
            "cx": camera.cx,
            "hfov_deg": math.degrees(2 * math.atan2(camera.width / 2, camera.fx)),
            "source": cam_source,
        },
        "half_width_m": half_width,
        "half_width_source": hw_source,
        "columns_per_roi": opts.columns,
        "roi_angles_deg": {n: math.degrees(sum(a) / len(a)) for n, a in angles.items()},
        "sense_act": (
            {
                "sense_s": sa.sense_s,
                "act_s": sa.act_s,
                "discard": sa.discard,
                "act_until": sa.act_until,
                "max_act_s": sa.max_act_s,
            }
            if cycle
            else None
        ),
        "controllers": controllers,
    }


def _fmt_eig(values: list[list[float]]) -> str:
    return ", ".join(f"{re:.4g}{im:+.4g}j" if abs(im) > 0 else f"{re:.4g}" for re, im in values)


def _fmt_verdict(r: dict[str, Any]) -> str:
    if not r["stable"]:
        mus = [complex(*m) for m in r.get("multipliers", [])]
        if not mus:
            return "UNSTABLE"
        worst = max(mus, key=abs)
        flips = abs(worst.imag) < 1e-12 and worst.real < 0
        how = ", flipping sign every cycle: it weaves" if flips else ""
        return f"UNSTABLE: an offset grows x{abs(worst):.3g} per {r['cycle_s']:g} s cycle{how}"
    words = "oscillates" if r["oscillatory"] else "no oscillation"
    extra = f", period {r['period_s']:.3g} s" if r["period_s"] else ""
    tc = r["time_constant_s"]
    return f"stable, {words}{extra}" + (f", time constant {tc:.3g} s" if tc else "")


def as_text(rep: dict[str, Any]) -> str:
    cam = rep["camera"]
    lines = [
        f"camera: {cam['width']} px wide, hfov {cam['hfov_deg']:.1f} deg ({cam['source']})",
        f"corridor half-width: {rep['half_width_m']:.3f} m ({rep['half_width_source']})",
        "ROI viewing angles (deg, + left): "
        + ", ".join(f"{n} {a:+.1f}" for n, a in rep["roi_angles_deg"].items()),
    ]
    sa = rep["sense_act"]
    if sa is not None:
        lines.append(
            f"sense/act: sense {sa['sense_s']:g} s (first {sa['discard']:.0%} discarded),"
            f" act {sa['act_s']:g} s"
        )
        if sa.get("act_until") == "heading":
            lines.append(
                "  act phases last until the measured heading change is u x act_s (at most"
                f" {sa['max_act_s']:g} s); the model below is exact for a body that turns"
                " at once (docs/control.md)"
            )
    else:
        lines.append("sense/act: off (continuous control)")
    for name, r in rep["controllers"].items():
        lines.append("")
        lines.append(f"{name} ({r['type']})")
        if not r["analysed"]:
            lines.append(f"  not analysed: {r['reason']}")
            continue
        rest = r["rest_point"]
        lines.append(f"  rest point      y = {rest['y_m']:+.4f} m, theta = 0 rad")
        if "c_s" in r:
            lines.append(f"  set point c     {r['c_s']:.4g} s")
        lines.append(f"  eigenvalues     {_fmt_eig(r['eigenvalues'])}  (1/s)")
        if r["closed_form_eigenvalues"] is not None:
            lines.append(f"  closed form     {_fmt_eig(r['closed_form_eigenvalues'])}")
        zeta = r["damping_ratio"]
        lines.append(f"  damping ratio   {zeta:.3g}" if zeta is not None else "  damping ratio   -")
        lines.append(f"  verdict         {_fmt_verdict(r)}  (continuous control)")
        sampled = r["sense_act"]
        if sampled is not None:
            mus = ", ".join(f"{abs(complex(*m)):.3g}" for m in sampled["multipliers"])
            lines.append(f"  with sense/act  |multipliers| per cycle {mus}")
            lines.append(f"                  {_fmt_eig(sampled['eigenvalues'])}  (1/s, equivalent)")
            lines.append(f"  verdict         {_fmt_verdict(sampled)}  (sense/act)")
    return "\n".join(lines) + "\n"


def analyze_command(
    config_path: Path, sets: Sequence[str], options: AnalyzeOptions, as_json: bool = False
) -> int:
    """``tauframe analyze``: the report on stdout, as text or JSON."""
    rep = report(config_path, sets, options)
    if as_json:
        sys.stdout.write(json.dumps(rep, indent=2) + "\n")
    else:
        sys.stdout.write(as_text(rep))
    return 0
