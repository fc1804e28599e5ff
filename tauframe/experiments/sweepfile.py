"""The sweep file: its model, reading it, and expanding it into validated runs.

A sweep file names a base config and what to vary (docs/ablations.md); every
combination of worlds, variants (named, ``grid``, ``zip``) and seeds is one run.
:func:`expand` resolves and validates all of them before the first one starts — a
typo in the sixtieth variant fails in a second, not after an hour — and counts them
first (:func:`check_size`), so ``seeds: 100000000`` is refused before anything is
listed. Running them is :mod:`tauframe.experiments.sweep`.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from tauframe.errors import ConfigError
from tauframe.experiments.executors import RunSpec

Key = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_]+)*$")]
Name = Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.+=-]*$", max_length=64)]
Overrides = dict[Key, Any]
#: default ``max_runs``: a day of 8 s runs on 16 cores; ``seeds: 100000000`` is a typo
MAX_RUNS = 10_000


class SweepFile(BaseModel):
    """The sweep file (docs/ablations.md). Overrides are ``dotted.key: value`` as with
    ``--set``; they apply in this order: ``set``, ``worlds``, ``variants``, ``grid``,
    ``zip``, the seed. ``grid`` is a product, ``zip`` pairs its lists element by
    element, and the named ``variants`` (if any) multiply both."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    version: Literal[1] = 1
    description: str | None = None
    base: str = Field(description="pipeline config, relative to the sweep file")
    set: Overrides = Field(default_factory=dict, description="applied to every run")
    variants: dict[Name, Overrides] | None = Field(None, min_length=1)
    grid: dict[Key, Annotated[list[Any], Field(min_length=1)]] = Field(default_factory=dict)
    zip: dict[Key, Annotated[list[Any], Field(min_length=1)]] = Field(default_factory=dict)
    seeds: list[Annotated[int, Field(ge=0)]] | Annotated[int, Field(ge=1)] = Field(
        default_factory=lambda: [0], description="a list, or N for 0..N-1"
    )
    seed_keys: list[Key] | None = Field(
        None, description="keys set to the seed; default seed (and platform.seed if it exists)"
    )
    worlds: dict[Name, Overrides] | None = Field(None, min_length=1)
    exclude: list[Annotated[dict[str, Any], Field(min_length=1)]] = Field(
        default_factory=list,
        description="combinations not run: world, variant or grid/zip keys -> a value or a list",
    )
    metrics: list[str] | None = Field(None, description="results.md columns; default: main ones")
    max_runs: int = Field(
        MAX_RUNS, ge=1, description="refuse a sweep of more runs (a typo in seeds: or grid:)"
    )

    @field_validator("zip")
    @classmethod
    def _equal_lengths(cls, value: dict[str, list[Any]]) -> dict[str, list[Any]]:
        if len({len(v) for v in value.values()}) > 1:
            sizes = ", ".join(f"{k}: {len(v)}" for k, v in value.items())
            raise ValueError(f"lists must have equal lengths (got {sizes})")
        return value

    @field_validator("exclude")
    @classmethod
    def _exclude_matches(cls, value: list[dict[str, Any]], info: ValidationInfo) -> Any:
        """Every ``exclude`` key names an axis of this sweep and every value one of its
        values: an exclusion that cannot match is a typo that would run what was meant
        to be left out."""
        import difflib

        d = info.data
        axes: dict[str, list[Any]] = {**d.get("grid", {}), **d.get("zip", {})}
        if d.get("worlds"):
            axes["world"] = list(d["worlds"])
        if d.get("variants"):
            axes["variant"] = list(d["variants"])
        for i, entry in enumerate(value):
            for key, wanted in entry.items():
                if key not in axes:
                    near = difflib.get_close_matches(key, list(axes), n=1)
                    hint = f"; did you mean {near[0]!r}?" if near else ""
                    raise ValueError(
                        f"[{i}]: {key!r} is not swept{hint}"
                        f" (axes: {', '.join(sorted(axes)) or 'none'})"
                    )
                for v in wanted if isinstance(wanted, list) else [wanted]:
                    if v not in axes[key]:
                        raise ValueError(
                            f"[{i}]: {key}: {v!r} is not one of its values {axes[key]}"
                        )
        return value

    @field_validator("seeds")
    @classmethod
    def _distinct(cls, value: list[int] | int) -> list[int] | int:
        if isinstance(value, list) and len(set(value)) != len(value):
            raise ValueError(f"a seed is repeated (got {value})")
        return value

    @model_validator(mode="after")
    def _disjoint(self) -> SweepFile:
        both = sorted(set(self.grid) & set(self.zip))
        if both:
            raise ValueError(f"{', '.join(both)}: in both grid and zip")
        return self

    @property
    def seed_count(self) -> int:
        return self.seeds if isinstance(self.seeds, int) else len(self.seeds)

    @property
    def seed_list(self) -> list[int]:
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)


#: sweep-file keys that ``--set`` may change (``--set seeds=3`` for a quick form of a
#: long sweep); no pipeline config has a top-level key of these names
SWEEP_KEYS = ("seeds", "seed_keys", "max_runs", "metrics")


def split_sets(sets: Sequence[str]) -> tuple[list[str], list[str]]:
    """``--set`` items for the sweep file itself (:data:`SWEEP_KEYS`), and the rest,
    which go to every run's pipeline config."""
    own = [s for s in sets if s.partition("=")[0].strip().split(".")[0] in SWEEP_KEYS]
    return own, [s for s in sets if s not in own]


def read_sweep(path: Path, sets: Sequence[str] = ()) -> SweepFile:
    """Load and check a sweep file, with ``sets`` (sweep-file keys only) applied; one
    line per problem, naming the file and key."""
    from tauframe.config.errors import format_errors
    from tauframe.config.loader import read_yaml, safe_load
    from tauframe.config.overrides import apply_overrides

    data = apply_overrides(read_yaml(path), sets, str(path))
    try:
        return SweepFile.model_validate(data)
    except ValidationError as exc:
        lines = safe_load(path.read_text(), str(path))[1]
        raise ConfigError(format_errors(str(path), data, exc, SweepFile, lines)) from None


def is_sweep_file(path: Path) -> bool:
    """Whether a YAML file is a sweep (it has ``base:``), not a pipeline config."""
    from tauframe.config.loader import read_yaml

    try:
        return "base" in read_yaml(path)
    except ConfigError:
        return False


def _yaml(value: Any) -> str:
    """A value as the YAML text of a ``--set``."""
    text = yaml.safe_dump(value, default_flow_style=True, width=2**31 - 1).strip()
    return text.removesuffix("\n...").strip()


def _label(assignments: dict[str, Any]) -> str:
    return ",".join(f"{k}={_yaml(v)}" for k, v in assignments.items())


def slug(text: str) -> str:
    """A directory name for a variant: readable where possible, unique by its hash."""
    import hashlib

    s = re.sub(r"[^A-Za-z0-9._=,+-]+", "_", text).strip("_.") or "base"
    if len(s) > 80 or s != text:
        s = f"{s[:72]}-{hashlib.sha1(text.encode()).hexdigest()[:6]}"
    return s


def variants(spec: SweepFile) -> list[tuple[str, str, dict[str, Any], dict[str, Any]]]:
    """(label, named variant or "", overrides, swept params) of every variant, in file
    order."""
    named = list((spec.variants or {"": {}}).items())
    grid = [
        dict(zip(spec.grid, combo, strict=True)) for combo in itertools.product(*spec.grid.values())
    ]
    n = len(next(iter(spec.zip.values()))) if spec.zip else 1
    zipped = [{k: v[i] for k, v in spec.zip.items()} for i in range(n)] if spec.zip else [{}]
    out = []
    for (name, over), g, z in itertools.product(named, grid, zipped):
        swept = {**g, **z}
        label = ",".join(p for p in (name, _label(swept)) if p) or "base"
        out.append((label, name, {**over, **swept}, swept))
    return out


def excluded(spec: SweepFile, world: str | None, name: str, swept: dict[str, Any]) -> bool:
    """Whether an ``exclude`` entry matches this world and variant: every key of the
    entry equal to (or, given a list, one of) the run's value."""
    values = {**swept, "world": world, "variant": name}
    for entry in spec.exclude:
        if all(values.get(k) in (v if isinstance(v, list) else [v]) for k, v in entry.items()):
            return True
    return False


def _combinations(spec: SweepFile) -> list[tuple[str | None, str, dict[str, Any]]]:
    """(world, variant name, swept values) of every world x variant, in file order."""
    worlds: list[str | None] = list(spec.worlds) if spec.worlds else [None]
    return [
        (w, name, swept) for w, (_, name, _, swept) in itertools.product(worlds, variants(spec))
    ]


#: above this many world x variant combinations, exclusions are not counted in advance
#: (the count is then an upper bound)
COUNT_EXCLUDED_UP_TO = 100_000


def count_runs(spec: SweepFile) -> dict[str, int]:
    """How many runs each part of the sweep contributes, counted without listing any
    (``seeds: 100000000`` as a list is 4 GB): worlds, variants, grid, zip, seeds."""
    return {
        "worlds": len(spec.worlds or {None: None}),
        "variants": len(spec.variants or {"": {}}),
        "grid": math.prod(len(v) for v in spec.grid.values()),
        "zip": len(next(iter(spec.zip.values()))) if spec.zip else 1,
        "seeds": spec.seed_count,
    }


def check_size(spec: SweepFile, path: Path, max_runs: int | None = None) -> int:
    """The number of runs, or a one-line ConfigError when it passes ``max_runs``
    (default: the file's ``max_runs``); a second, whatever the size."""
    limit = max_runs if max_runs is not None else spec.max_runs
    parts = count_runs(spec)
    total = math.prod(parts.values())
    dropped = 0
    if spec.exclude and total // parts["seeds"] <= COUNT_EXCLUDED_UP_TO:
        dropped = sum(excluded(spec, *c) for c in _combinations(spec)) * parts["seeds"]
        total -= dropped
    if total > limit:
        sizes = {k: str(n) for k, n in parts.items()}
        sizes["grid"] = "x".join(str(len(v)) for v in spec.grid.values())
        shown = " x ".join(f"{sizes[k]} {k}" for k, n in parts.items() if n > 1) or "1"
        shown += f", less {dropped} excluded" if dropped else ""
        raise ConfigError(
            [
                f"{path}: {total} runs ({shown}); at most {limit} (max_runs: in the sweep"
                " file, or --max-runs, to allow more)"
            ]
        )
    return total


def expand(
    spec: SweepFile,
    path: Path,
    registry: Any,
    extra_sets: Sequence[str] = (),
    max_runs: int | None = None,
) -> list[RunSpec]:
    """Every run of the sweep, each config resolved and validated (with the pipeline's
    cross-section checks); all problems of all runs are raised together. The runs are
    counted first: more than ``max_runs`` (default: the file's) is refused at once."""
    check_size(spec, path, max_runs)
    from tauframe.config.loader import read_yaml
    from tauframe.config.model import dump, load, validate
    from tauframe.config.overrides import apply_overrides, section_defaults
    from tauframe.core.pipeline import Pipeline

    base = (path.parent / spec.base) if not Path(spec.base).is_absolute() else Path(spec.base)
    if base.is_dir():
        raise ConfigError([f"{path}: base: {str(base)!r} is a folder; expected a config file"])
    if not base.is_file():
        raise ConfigError([f"{path}: base: no such config file {str(base)!r}"])
    raw, defaults = read_yaml(base), section_defaults(registry)

    def resolve(sets: list[str]) -> Any:
        try:  # the base is parsed once; load() again only to word a problem with lines
            return validate(apply_overrides(raw, sets, str(base), defaults), registry, str(base))
        except ConfigError:
            return load(base, registry, sets)

    common = [f"{k}={_yaml(v)}" for k, v in spec.set.items()] + list(extra_sets)
    worlds: list[tuple[str | None, dict[str, Any]]] = [(None, {})]
    if spec.worlds:
        worlds = list(spec.worlds.items())
    problems: dict[str, None] = {}
    runs: list[RunSpec] = []
    checked: set[str] = set()
    names: set[str] = set()
    for (world, wover), (label, name, over, swept) in itertools.product(worlds, variants(spec)):
        if excluded(spec, world, name, swept):
            continue
        where = f"{path}: variant {label!r}" + (f", world {world!r}" if world else "")
        sets = common + [f"{k}={_yaml(v)}" for k, v in {**wover, **over}.items()]
        folder = slug(label) + (f"/{slug(world)}" if world else "")
        if folder in names:
            folder = f"{folder}-{len(names)}"
        names.add(folder)
        keys = spec.seed_keys
        for seed in spec.seed_list:
            try:
                keys = keys or _seed_keys(resolve(sets))
                config = resolve([*sets, *(f"{k}={seed}" for k in keys)])
                text = dump(config)
                if text not in checked:
                    Pipeline.check_only(config, registry, str(base))
                    checked.add(text)
            except ConfigError as exc:
                problems.update(dict.fromkeys(f"{where}: {p}" for p in exc.problems))
                break
            source = f"{path} [{label}{f' @ {world}' if world else ''}, seed {seed}]"
            runs.append(
                RunSpec(f"{folder}/seed{seed:03d}", label, world, seed, swept, text, source)
            )
    if problems:
        raise ConfigError(list(problems))
    return runs


def _seed_keys(config: Any) -> list[str]:
    fields = getattr(type(getattr(config, "platform", None)), "model_fields", {})
    return ["seed", "platform.seed"] if "seed" in fields else ["seed"]
