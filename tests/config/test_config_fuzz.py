"""Property-based tests of the config loader: whatever YAML-shaped input it gets, it
raises nothing but ConfigError (one line per problem, each naming the file), and a
config it accepts round-trips through the saved form unchanged."""

from __future__ import annotations

import copy
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tauframe.config.loader import read_yaml
from tauframe.config.model import dump, load
from tauframe.core.pipeline import Pipeline
from tauframe.errors import ConfigError
from tauframe.extend.registry import Registry

ROOT = Path(__file__).resolve().parents[2]
FUZZ = settings(
    max_examples=120,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
EXPLICIT = {
    "platform": {"type": "synthetic", "frames": 5},
    "rois": {
        "type": "explicit",
        "regions": [
            {"name": "left", "x0": 0.0, "y0": 0.0, "x1": 0.4, "y1": 0.6},
            {"name": "right", "x0": 0.6, "y0": 0.0, "x1": 1.0, "y1": 0.6},
        ],
    },
    "controllers": {
        "balance": {"type": "tau_balancing", "pairs": [{"left": "left", "right": "right", "k": 1}]}
    },
    "supervisor": {"rules": [{"when": "any", "use": "balance"}]},
    "faults": {"drop": {"p": 0.1}, "stall": {"start_s": 1.0, "duration_s": 0.5}},
}


@pytest.fixture(scope="module")
def bases(registry: Registry) -> list[dict[str, Any]]:
    """Valid configs, every default filled in: the shapes mutations start from."""
    out = [yaml.safe_load(dump(load(ROOT / "configs" / "demo.yaml", registry)))]
    cfg = ROOT / "configs" / "corridor.yaml"
    if cfg.is_file():
        out.append(yaml.safe_load(dump(load(cfg, registry))))
    out.append(EXPLICIT)
    return out


@pytest.fixture(scope="module")
def target(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz") / "fuzz.yaml"


scalars = (
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**12), max_value=10**12)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=12)
    | st.sampled_from(["orb", "pyrlk", "paper5", "any", "balance", "synthetic", "1e400", "nan"])
)
values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)


def paths(data: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += paths(v, (*prefix, i))
    return out


def near(key: str, how: int) -> str:
    """A key one edit away from a real one: what a typo makes."""
    if not key:
        return "x"
    i = how % len(key)
    edits = [
        key[:i] + key[i + 1 :],  # a letter left out
        key[:i] + key[i] + key[i:],  # a letter doubled
        key[:i] + key[i + 1 : i + 2] + key[i : i + 1] + key[i + 2 :],  # two swapped
        key.upper(),
        key + "s",
    ]
    return edits[how % len(edits)] or "x"


@st.composite
def mutated(draw: st.DrawFn, bases: list[dict[str, Any]]) -> Any:
    """A valid config with a few random changes: wrong values in valid-looking
    sections, keys near real ones, keys removed, sections replaced."""
    data: Any = copy.deepcopy(draw(st.sampled_from(bases)))
    for _ in range(draw(st.integers(1, 3))):
        where = draw(st.sampled_from(paths(data)))
        kind = draw(st.sampled_from(["value", "typo", "drop", "extra"]))
        if not where:
            if kind == "value":
                data = draw(values)
            continue
        parent: Any = data
        for part in where[:-1]:
            parent = parent[part]
        last = where[-1]
        if kind == "value":
            parent[last] = draw(values)
        elif kind == "typo" and isinstance(last, str):
            parent[near(last, draw(st.integers(0, 50)))] = parent.pop(last)
        elif kind == "drop":
            del parent[last]
        elif kind == "extra" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(values)
        if not isinstance(data, dict | list):
            break
    return data


def check(target: Path, registry: Registry, overrides: Sequence[str] = ()) -> Any:
    """Load and cross-check as `tauframe validate` does; only ConfigError may escape."""
    try:
        config = load(target, registry, overrides)
        Pipeline.check_only(config, registry, str(target))
    except ConfigError as exc:
        assert exc.problems
        for line in exc.problems:
            assert "\n" not in line and line.startswith(str(target)), line
            assert len(line) < 2000
        return None
    return config


def round_trips(config: Any, target: Path, registry: Registry) -> None:
    text = dump(config)
    target.write_text(text)
    again = load(target, registry)
    assert again == config
    assert dump(again) == text


@FUZZ
@given(data=st.data())
def test_config_fuzz_mutated_configs_raise_only_config_errors(
    data: st.DataObject, bases: list[dict[str, Any]], target: Path, registry: Registry
) -> None:
    doc = data.draw(mutated(bases))
    target.write_text(yaml.safe_dump(doc, allow_unicode=True))
    config = check(target, registry)
    if config is not None:
        round_trips(config, target, registry)


@FUZZ
@given(doc=values)
def test_config_fuzz_arbitrary_documents_raise_only_config_errors(
    doc: Any, target: Path, registry: Registry
) -> None:
    target.write_text(yaml.safe_dump(doc, allow_unicode=True))
    check(target, registry)


@FUZZ
@given(text=st.text(alphabet=st.sampled_from(list("ab:-[]{}&*!|>'\"#%@`,?\t\n 01.")), max_size=60))
def test_config_fuzz_arbitrary_text_raises_only_config_errors(
    text: str, target: Path, registry: Registry
) -> None:
    target.write_text("platform: {type: synthetic, frames: 5}\n" + text)
    check(target, registry)


@FUZZ
@given(data=st.data())
def test_config_fuzz_set_overrides_raise_only_config_errors(
    data: st.DataObject, bases: list[dict[str, Any]], target: Path, registry: Registry
) -> None:
    base = data.draw(st.sampled_from(bases))
    target.write_text(yaml.safe_dump(base))
    keys = [".".join(map(str, p)) for p in paths(base) if p]
    key = data.draw(st.sampled_from(keys) | st.text(max_size=12))
    value = data.draw(st.text(max_size=20) | values.map(lambda v: yaml.safe_dump(v).strip()))
    config = check(target, registry, [f"{key}={value}"])
    if config is not None:
        round_trips(config, target, registry)


def test_config_fuzz_valid_bases_round_trip(
    bases: list[dict[str, Any]], target: Path, registry: Registry
) -> None:
    """The starting points are valid: mutations explore around accepted configs."""
    for base in bases:
        target.write_text(yaml.safe_dump(base))
        config = check(target, registry)
        assert config is not None
        round_trips(config, target, registry)
        assert read_yaml(target) == yaml.safe_load(dump(config))
