"""The supervisor's speed caps: how fast the readings allow, whatever the law asks.

Why apart from the laws: a law steers on its ROIs and asks for its configured speed;
what it cannot see (a side with no features, a point seen slowly) limits every law
alike, so the supervisor applies it to whichever one is selected.
"""

from __future__ import annotations

import math

from tauframe.config.settings import SupervisorConfig
from tauframe.core.classify import seen, usable
from tauframe.core.types import Readings


def speed_cap(readings: Readings, config: SupervisorConfig, sensed_v: float) -> float:
    """The fastest the readings allow, m/s (inf: no cap). ``headway_s``: no faster
    than reaches the nearest point seen in that time (tau x ``sensed_v``, the speed
    it was sensed at, is its distance along the heading), so a window sensed slowly
    cannot send the robot at full speed into what it saw. ``unseen_speed``: no
    faster than that while a side has no reading — a wall whose texture gives no
    features is still a wall, and a robot yawed towards it has only the other side
    to correct with."""
    cap = math.inf
    h = config.headway_s
    taus = [v for n in readings if (v := usable(readings, n)) is not None]
    if h is not None and taus and sensed_v > 0:
        cap = min(taus) * sensed_v / h
    slow = config.unseen_speed
    if slow is not None:
        cl = config.classify
        if not (seen(readings, cl.left) and seen(readings, cl.right)):
            cap = min(cap, slow)
    return cap
