"""Config loading: YAML, --set, validation and its one-line errors, the saved config."""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from typing import Any, ClassVar

import pytest
import yaml
from pydantic import BaseModel, ConfigDict

from tauframe.config.loader import read_yaml
from tauframe.config.model import dump, json_schema, load, validate
from tauframe.config.overrides import apply_overrides
from tauframe.errors import ConfigError
from tauframe.extend.hookspecs import hookimpl
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry

ROOT = Path(__file__).resolve().parents[2]
SEED_MODULES = [
    "detectors.orb",
    "flow.pyrlk",
    "tau.magnitude",
    "rois.paper5",
    "controllers.tau_balancing",
    "platforms.synthetic",
    "platforms.replay",
]


class DenseConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    spacing_px: int = 10


class Dense:
    """A throwaway second detector: with two, the section is a discriminated union."""

    name: ClassVar[str] = "dense"
    Config: ClassVar[type[BaseModel]] = DenseConfig

    def __init__(self, config: BaseModel) -> None:
        self.config = config

    def detect(self, image: Any, mask: Any, max_points: int) -> Any: ...


class DensePlugin:
    @hookimpl
    def register_detectors(self, register: Any) -> None:
        register(Dense)


def seed_registry(*extra: tuple[str, object]) -> Registry:
    plugins = [
        (f"seed-{m}", importlib.import_module(f"tauframe.plugins.{m}")) for m in SEED_MODULES
    ]
    return build_registry(build_plugin_manager(autoload=False, plugins=[*plugins, *extra]))


@pytest.fixture(scope="module")
def single() -> Registry:
    """One detector registered: the detector section is a plain model."""
    return seed_registry()


@pytest.fixture(scope="module")
def union() -> Registry:
    """Two detectors registered: the detector section is a discriminated union."""
    return seed_registry(("acme-dense", DensePlugin()))


MINIMAL = {"version": 1, "platform": {"type": "synthetic", "frames": 5}}


def errors_of(data: dict[str, Any], registry: Registry, source: str = "x.yaml") -> list[str]:
    with pytest.raises(ConfigError) as exc:
        validate(data, registry, source)
    for line in exc.value.problems:
        assert "\n" not in line
        assert line.startswith(f"{source}: ") or line.startswith(f"{source}:")
    return exc.value.problems


def write(tmp_path: Path, text: str, name: str = "cfg.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("which", ["single", "union"])
def test_config_unknown_type_suggests_nearest(which: str, request: pytest.FixtureRequest) -> None:
    registry = request.getfixturevalue(which)
    data = {**MINIMAL, "detector": {"type": "orbb"}}
    (line,) = errors_of(data, registry)
    assert line.startswith("x.yaml: detector.type: unknown type 'orbb'; did you mean 'orb'?")
    assert "(registered: " in line and "orb" in line.rsplit("registered:", 1)[1]


@pytest.mark.parametrize("which", ["single", "union"])
def test_config_type_is_required_with_one_stage_or_several(
    which: str, request: pytest.FixtureRequest
) -> None:
    data = {**MINIMAL, "detector": {"fast_threshold": 10}}
    (line,) = errors_of(data, request.getfixturevalue(which))
    assert line.startswith("x.yaml: detector.type: missing 'type:' naming the stage")
    assert "orb" in line


def test_config_union_selects_the_stage_by_type(union: Registry) -> None:
    cfg: Any = validate({**MINIMAL, "detector": {"type": "dense", "spacing_px": 4}}, union, "x")
    assert (cfg.detector.type, cfg.detector.spacing_px) == ("dense", 4)
    (line,) = errors_of({**MINIMAL, "detector": {"type": "dense", "fast_threshold": 3}}, union)
    assert "detector.fast_threshold: unknown key 'fast_threshold'" in line
    assert "(allowed: spacing_px, type)" in line


def test_config_unknown_key_suggests_and_lists_allowed(single: Registry) -> None:
    (line,) = errors_of({**MINIMAL, "flow": {"type": "pyrlk", "win_sz": 9}}, single)
    assert line.startswith(
        "x.yaml: flow.win_sz: unknown key 'win_sz'; did you mean 'win_size'? (allowed: "
    )
    assert "max_level" in line and "fb_max_px" in line
    (line,) = errors_of({**MINIMAL, "supervisor": {"redetect": {"min_ratoi": 0.5}}}, single)
    assert "supervisor.redetect.min_ratoi: unknown key 'min_ratoi'; did you mean 'min_ratio'?" in (
        line
    )


def test_config_unknown_section_suggests_nearest(single: Registry) -> None:
    (line,) = errors_of({**MINIMAL, "detectr": {"type": "orb"}}, single)
    assert "x.yaml: detectr: unknown key 'detectr'; did you mean 'detector'?" in line


def test_config_controller_mapping_errors_name_the_controller(single: Registry) -> None:
    data = {**MINIMAL, "controllers": {"main": {"type": "tau_balancng"}}}
    (line,) = errors_of(data, single)
    assert "controllers.main.type: unknown type 'tau_balancng'; did you mean 'tau_balancing'?" in (
        line
    )
    data = {**MINIMAL, "controllers": {"main": {"type": "tau_balancing", "v": -1}}}
    (line,) = errors_of(data, single)
    assert line == "x.yaml: controllers.main.v: must be greater than or equal to 0 (got -1)"


def test_config_every_problem_is_its_own_line(single: Registry) -> None:
    data = {
        **MINIMAL,
        "flow": {"type": "pyrlk", "win_size": 1},
        "rois": {"type": "paper5", "statistic": "trimed_mean"},
    }
    lines = errors_of(data, single)
    assert lines == [
        "x.yaml: flow.win_size: must be greater than or equal to 3 (got 1)",
        "x.yaml: rois.statistic: must be 'trimmed_mean', 'median' or 'mean'"
        " (got 'trimed_mean'); did you mean 'trimmed_mean'?",
    ]


def test_config_version_must_be_one(single: Registry) -> None:
    (line,) = errors_of({**MINIMAL, "version": 2}, single)
    assert line == "x.yaml: version: must be 1 (got 2)"


def test_config_platform_section_is_required(single: Registry) -> None:
    (line,) = errors_of({"version": 1}, single)
    assert line == "x.yaml: platform: required field is missing"


def test_config_missing_stage_kind_is_reported(tmp_path: Path) -> None:
    orb = importlib.import_module("tauframe.plugins.detectors.orb")
    registry = build_registry(build_plugin_manager(autoload=False, plugins=[("o", orb)]))
    (line,) = errors_of(MINIMAL, registry)
    assert "no stage registered for platform (platform)" in line


def test_config_errors_carry_yaml_line_numbers(tmp_path: Path, single: Registry) -> None:
    path = write(
        tmp_path,
        "version: 1\nplatform:\n  type: synthetic\n  frames: 5\n"
        "flow:\n  type: pyrlk\n  win_size: 1\ndetector: {type: orbb}\n",
    )
    with pytest.raises(ConfigError) as exc:
        load(path, single)
    assert sorted(exc.value.problems) == [
        f"{path}:7: flow.win_size: must be greater than or equal to 3 (got 1)",
        f"{path}:8: detector.type: unknown type 'orbb'; did you mean 'orb'? (registered: orb)",
    ]


def test_config_overridden_value_has_no_file_line(tmp_path: Path, single: Registry) -> None:
    path = write(tmp_path, "version: 1\nplatform:\n  type: synthetic\n  frames: 5\n")
    with pytest.raises(ConfigError) as exc:
        load(path, single, ["platform.frames=-1"])
    assert exc.value.problems == [f"{path}: platform.frames: must be greater than 0 (got -1)"]


def test_config_set_overrides_parse_values_as_yaml(tmp_path: Path, single: Registry) -> None:
    path = write(tmp_path, yaml.safe_dump(MINIMAL))
    cfg: Any = load(
        path,
        single,
        [
            "platform.frames=7",
            "flow.fb_max_px=null",
            "supervisor.sense_act.enabled=false",
            "controllers.balance.v=0.25",
            "seed=3",
        ],
    )
    assert cfg.platform.frames == 7
    assert cfg.flow.fb_max_px is None  # section created on the way
    assert cfg.supervisor.sense_act.enabled is False
    assert cfg.controllers["balance"].v == 0.25  # the default controller, tuned
    assert cfg.seed == 3


def test_config_set_into_list_items_and_errors() -> None:
    data = {"supervisor": {"rules": [{"when": "any", "use": "a"}]}}
    out = apply_overrides(data, ["supervisor.rules.0.use=b"], "c.yaml")
    assert out["supervisor"]["rules"][0]["use"] == "b"
    assert data["supervisor"]["rules"][0]["use"] == "a"  # the input is not changed
    with pytest.raises(ConfigError, match=r"c.yaml: --set supervisor.rules.3.use: no list item"):
        apply_overrides(data, ["supervisor.rules.3.use=b"], "c.yaml")
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        apply_overrides(data, ["seed"], "c.yaml")
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        apply_overrides(data, ["a..b=1"], "c.yaml")
    with pytest.raises(ConfigError, match=r"--set seed.x: seed is a value, not a section"):
        apply_overrides({"seed": 1}, ["seed.x=2"], "c.yaml")
    with pytest.raises(ConfigError, match=r"--set seed: value '\[1' is not valid YAML"):
        apply_overrides({}, ["seed=[1"], "c.yaml")


def test_config_set_into_a_left_out_section_starts_from_its_default(
    tmp_path: Path, union: Registry
) -> None:
    path = write(tmp_path, yaml.safe_dump(MINIMAL))
    tuned: Any = load(path, union, ["detector.fast_threshold=7"])
    assert (tuned.detector.type, tuned.detector.fast_threshold) == ("orb", 7)
    switched: Any = load(path, union, ["detector.type=dense"])
    assert (switched.detector.type, switched.detector.spacing_px) == ("dense", 10)
    renamed: Any = load(path, union, ["controllers.main.type=tau_balancing"])
    assert set(renamed.controllers) == {"balance", "main"}


def test_config_set_type_switch_reports_keys_the_new_stage_lacks(union: Registry) -> None:
    data = apply_overrides(
        {**MINIMAL, "detector": {"type": "orb", "n_levels": 4}}, ["detector.type=dense"], "c"
    )
    (line,) = errors_of(data, union)
    assert "detector.n_levels: unknown key 'n_levels' (allowed: spacing_px, type)" in line


def test_config_saved_config_loads_back_to_the_same_model(tmp_path: Path, single: Registry) -> None:
    path = write(tmp_path, yaml.safe_dump(MINIMAL))
    config = load(path, single, ["flow.win_size=15"])
    text = dump(config)
    saved = yaml.safe_load(text)
    # every default is filled in, so the saved file does not depend on tauframe's defaults
    assert saved["detector"]["type"] == "orb"
    assert saved["rois"]["trim"] == 0.15
    assert saved["supervisor"]["redetect"]["min_ratio"] == 0.7
    assert saved["controllers"]["balance"]["type"] == "tau_balancing"
    again = load(write(tmp_path, text, "saved.yaml"), single)
    assert again == config
    assert dump(again) == text


def test_config_read_yaml_rejects_bad_files(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such config file"):
        read_yaml(tmp_path / "absent.yaml")
    with pytest.raises(ConfigError, match=r"bad.yaml:2: a: YAML syntax error at column \d+"):
        read_yaml(write(tmp_path, "a: 1\n b: [\n", "bad.yaml"))
    with pytest.raises(ConfigError, match="expected a mapping of sections, got list"):
        read_yaml(write(tmp_path, "- 1\n- 2\n"))
    with pytest.raises(ConfigError, match="not UTF-8"):
        (tmp_path / "bin.yaml").write_bytes(b"a: \xff\xfe\n")
        read_yaml(tmp_path / "bin.yaml")
    assert read_yaml(write(tmp_path, "# nothing\n")) == {}


def test_config_yaml_is_safe_loaded(tmp_path: Path) -> None:
    path = write(tmp_path, "seed: !!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(ConfigError, match="YAML error"):
        read_yaml(path)


def test_config_schema_lists_every_registered_stage(registry: Registry) -> None:
    schema = json_schema(registry)
    text = json.dumps(schema)
    tags = set()
    for definition in schema.get("$defs", {}).values():
        tag = definition.get("properties", {}).get("type", {})
        if "const" in tag:
            tags.add(tag["const"])
        tags.update(tag.get("enum", []))
    assert {s.name for s in registry} <= tags
    assert set(schema["properties"]) >= {"version", "platform", "detector", "controllers"}
    assert "win_size" in text
