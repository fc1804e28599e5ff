"""The registry: one provider per (kind, name), stage classes checked on registration."""

from __future__ import annotations

import importlib
from typing import Any, ClassVar

import pytest
from pydantic import BaseModel, ConfigDict

import tauframe
from tauframe.config.model import validate
from tauframe.core.stages import KINDS, STAGE_KINDS
from tauframe.errors import PluginError
from tauframe.extend import hookspecs
from tauframe.extend.hookspecs import HOOK_KINDS, hookimpl
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry, suggest

SEED = {
    "detector": "orb",
    "flow": "pyrlk",
    "tau": "magnitude",
    "rois": "paper5",
    "controller": "tau_balancing",
    "platform": "synthetic",
}


class Empty(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class FakeOrb:
    """A second detector called 'orb', as a careless third party might ship."""

    name: ClassVar[str] = "orb"
    Config: ClassVar[type[BaseModel]] = Empty

    def __init__(self, config: BaseModel) -> None:
        self.config = config

    def detect(self, image: Any, mask: Any, max_points: int) -> Any:
        raise AssertionError("never called")


def detectors_plugin(*classes: Any) -> object:
    class Plugin:
        @hookimpl
        def register_detectors(self, register: Any) -> None:
            for cls in classes:
                register(cls)

    return Plugin()


def registry_of(*plugins: tuple[str, object]) -> Registry:
    return build_registry(build_plugin_manager(autoload=False, plugins=plugins))


def test_registry_builtins_come_through_the_tauframe_distribution(registry: Registry) -> None:
    for kind, name in SEED.items():
        info = registry.get(kind, name)
        assert info.distribution == "tauframe"
        assert info.version == tauframe.__version__
        assert info.plugin.startswith("tauframe-")
        assert info.cls.__module__.startswith("tauframe.plugins.")


def test_registry_every_kind_has_a_hook() -> None:
    """The hookspecs are written out for plugin authors; each row of the table of
    kinds must have its own, taking ``register``, and there must be no other."""
    assert sorted(HOOK_KINDS.values()) == sorted(KINDS)
    specs = {
        name
        for name, fn in vars(hookspecs).items()
        if callable(fn) and hasattr(fn, "tauframe_spec")
    }
    assert specs == {row.hook for row in STAGE_KINDS}
    for row in STAGE_KINDS:
        fn = getattr(hookspecs, row.hook)
        assert fn.__code__.co_varnames[: fn.__code__.co_argcount] == ("register",), row
        assert f"kind ``{row.kind}``" in (fn.__doc__ or ""), row


def test_registry_stage_class_carries_its_name_and_config(registry: Registry) -> None:
    for info in registry:
        assert info.cls.name == info.name
        assert issubclass(info.cls.Config, BaseModel)
        assert info.cls.Config.model_config.get("extra") == "forbid", info


def test_registry_duplicate_provider_error_names_both() -> None:
    orb = importlib.import_module("tauframe.plugins.detectors.orb")
    with pytest.raises(PluginError, match="detector 'orb' is provided twice") as exc:
        registry_of(("tauframe-orb", orb), ("acme-detectors", detectors_plugin(FakeOrb)))
    assert "'tauframe-orb'" in str(exc.value)
    assert "'acme-detectors'" in str(exc.value)


def test_registry_duplicate_of_installed_stage_names_the_distribution() -> None:
    pm = build_plugin_manager(plugins=[("acme-detectors", detectors_plugin(FakeOrb))])
    with pytest.raises(PluginError, match="provided twice") as exc:
        build_registry(pm)
    assert f"tauframe {tauframe.__version__} (plugin 'tauframe-orb')" in str(exc.value)
    assert "'acme-detectors'" in str(exc.value)


def _stage(**attrs: Any) -> type:
    base: dict[str, Any] = {"name": "bad", "Config": Empty, "detect": lambda self, *a: None}
    base.update(attrs)
    return type("BadDetector", (), {k: v for k, v in base.items() if v is not None})


class WithType(BaseModel):
    type: str = "x"


class Loose(BaseModel):
    model_config = ConfigDict(frozen=True)


class Thawed(BaseModel):
    model_config = ConfigDict(extra="forbid")


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (_stage(name=None), "class attribute 'name' must be an identifier string"),
        (_stage(name="two words"), "class attribute 'name' must be an identifier string"),
        (_stage(name=3), "class attribute 'name' must be an identifier string"),
        (_stage(Config=None), "class attribute 'Config' must be a pydantic model class"),
        (_stage(Config=dict), "class attribute 'Config' must be a pydantic model class"),
        (_stage(Config=Empty()), "class attribute 'Config' must be a pydantic model class"),
        (_stage(Config=WithType), "must not define 'type'"),
        (_stage(Config=Loose), r'its Config needs model_config extra="forbid"'),
        (_stage(Config=Thawed), r"its Config needs model_config frozen=True"),
        (_stage(detect=None), r"missing method\(s\) detect of a detector"),
        (_stage(detect=3), r"missing method\(s\) detect of a detector"),
        (FakeOrb(Empty()), "takes the stage class, not an instance"),
    ],
)
def test_registry_bad_stage_class_is_a_clear_plugin_error(cls: Any, message: str) -> None:
    with pytest.raises(PluginError, match=message) as exc:
        registry_of(("acme-bad", detectors_plugin(cls)))
    assert "plugin 'acme-bad' registered detector" in str(exc.value)


def test_registry_platform_needs_context_manager_methods() -> None:
    class NoEnter:
        name: ClassVar[str] = "half"
        Config: ClassVar[type[BaseModel]] = Empty

        def frames(self) -> Any: ...
        def apply(self, command: Any) -> None: ...
        def facts(self) -> Any: ...
        def metrics(self) -> Any: ...

    class Plugin:
        @hookimpl
        def register_platforms(self, register: Any) -> None:
            register(NoEnter)

    with pytest.raises(PluginError, match=r"missing method\(s\) __enter__, __exit__ of a platform"):
        registry_of(("acme-platform", Plugin()))


def test_registry_hook_that_raises_is_a_plugin_error_naming_it() -> None:
    class Plugin:
        @hookimpl
        def register_flow(self, register: Any) -> None:
            raise ImportError("no module named 'scipy'")

    with pytest.raises(PluginError, match="plugin 'acme-flow': register_flow raised ImportError"):
        registry_of(("acme-flow", Plugin()))


def test_registry_get_unknown_name_suggests_nearest(registry: Registry) -> None:
    with pytest.raises(KeyError, match="unknown detector 'orbb'; did you mean 'orb'"):
        registry.get("detector", "orbb")


def test_registry_suggest_stays_quiet_for_unrelated_names() -> None:
    assert suggest("orbb", ["orb", "fast"]) == "; did you mean 'orb'?"
    assert suggest("zzz", ["orb", "fast"]) == ""


def test_registry_iterates_sorted_and_attributes_unpackaged_plugins() -> None:
    orb = importlib.import_module("tauframe.plugins.detectors.orb")
    fast = importlib.import_module("tauframe.plugins.flow.pyrlk")
    reg = registry_of(("b-flow", fast), ("a-orb", orb))
    assert [(s.kind, s.name) for s in reg] == [("detector", "orb"), ("flow", "pyrlk")]
    assert len(reg) == 2
    assert reg.get("flow", "pyrlk").provider == (
        "plugin 'b-flow' (not from an installed distribution)"
    )


def test_registry_build_makes_the_stage_a_section_names(registry: Registry) -> None:
    config = validate({"platform": {"type": "synthetic"}}, registry, "test")
    detector = registry.build("detector", config.detector)
    assert type(detector) is registry.get("detector", "orb").cls
    assert detector.config == config.detector
    with pytest.raises(KeyError, match="unknown rois 'orb'"):
        registry.build("rois", config.detector)


def test_public_api_all_lists_every_lazy_export_and_each_resolves() -> None:
    """`tauframe.__all__`, the lazy export table and the names a type checker sees are
    three spellings of one list: they must agree, and every name must import."""
    import tauframe

    exports = set(tauframe._EXPORTS)
    assert set(tauframe.__all__) == exports | {"__version__", "testing"}
    for name in sorted(exports):
        assert getattr(tauframe, name) is not None, name
    assert tauframe.testing.check_stage is not None
