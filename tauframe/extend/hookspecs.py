"""The hooks a tauframe plugin may implement.

One hook per stage kind. Each receives ``register``, a function bound to that kind:
``register(StageClass)``. Binding the kind to the hook (rather than one generic hook
taking a kind string) lets pluggy's ``check_pending`` catch a misspelt hook and lets
the registry attribute every stage to the distribution that provided it.

The hooks are written out (not generated from :data:`tauframe.core.stages.STAGE_KINDS`)
because they are what a plugin author reads and what pluggy checks implementations
against; ``HOOK_KINDS`` comes from the table, and a test keeps the two in step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pluggy

from tauframe.core.stages import STAGE_KINDS

hookspec = pluggy.HookspecMarker("tauframe")
hookimpl = pluggy.HookimplMarker("tauframe")

Register = Callable[[type[Any]], None]


@hookspec
def register_detectors(register: Register) -> None:
    """Register feature detectors (kind ``detector``)."""


@hookspec
def register_flow(register: Register) -> None:
    """Register sparse flow estimators (kind ``flow``)."""


@hookspec
def register_tau(register: Register) -> None:
    """Register tau estimators (kind ``tau``)."""


@hookspec
def register_rois(register: Register) -> None:
    """Register ROI layouts (kind ``rois``)."""


@hookspec
def register_controllers(register: Register) -> None:
    """Register steering laws (kind ``controller``)."""


@hookspec
def register_platforms(register: Register) -> None:
    """Register platforms (kind ``platform``)."""


#: hook name -> stage kind
HOOK_KINDS: dict[str, str] = {k.hook: k.kind for k in STAGE_KINDS}
