"""The ``pybullet`` platform (closed-loop simulation) and the ``eulerian`` tau stage.

The package is the entry-point module ``tauframe.plugins.platforms.pybullet_sim``;
its modules hold one concern each: worlds (2-D geometry), textures, meshes (OBJ
files and their cache), camera, renderer (connection, EGL fallback), scene
(pybullet bodies), robot, episode (metrics), platform, eulerian (ideal sensing).
Nothing imports pybullet until a platform is entered.
"""

from __future__ import annotations

from tauframe.extend.hookspecs import Register, hookimpl

from .eulerian import EulerianTau
from .platform import PybulletPlatform


@hookimpl
def register_platforms(register: Register) -> None:
    register(PybulletPlatform)


@hookimpl
def register_tau(register: Register) -> None:
    register(EulerianTau)
