"""The ``gaze`` section: the active camera's stabilisation law (tauframe/core/gaze.py).

Kept apart from settings.py, which re-exports it, so each module stays one topic
and under 400 lines; like faults, it is a core section because the gaze couples
the supervisor's command with the platform's pan joint (docs/gaze.md).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from tauframe.config.base import Strict


class GazeConfig(Strict):
    """Steer a pan joint so the camera does not rotate with the body (docs/gaze.md).

    The body's yaw rate for the next interval comes from ``source``: ``command``
    (the u just sent: exact for a kinematic robot, blind to slip and to a dynamic
    body's lag), ``motion`` (the default: the gyro or odometry rate the platform
    measured over the last interval: one frame late, but what the body really did;
    the command where nothing is measured), ``auto`` (the command plus the slip the
    gyro measured over the last interval). A skid-steer body answers a step in u
    over several frames, so a command-led camera turns before the body does and
    its flow rotates (measured: the straight corridor failed with ``auto`` and
    succeeded with ``motion``, docs/gaze.md).
    The camera is brought back towards the body's heading (``recentre``) when it
    passes ``range_rad`` or once the body has driven straight for ``settle_s``; the
    frames whose flow saw that motion are ``discard``-ed (the last decision is held)
    or left to the tau stage's derotation (``derotate``: the platform's omega
    includes the pan rate).

    ``follow_k`` closes the heading loop a rigid camera closed by itself: a rigid
    camera's view turns with the body, so the laws' tau imbalance also measured the
    body's heading; a stabilised view does not, and a balance law alone then lets
    the heading drift (measured: a collision after 7 s in a 12 m corridor). The
    command's u gets ``follow_k`` x the camera's heading relative to the body, so
    the law's imbalance sets the heading off the camera's and the body follows.

    ``turn_with_body``: while the supervisor's class is ``turn`` (a corner), a
    camera held on the old heading keeps looking at the end wall while the body
    turns away, and ``follow_k`` would pull the body back to it (measured: L
    corners ended at the end wall). So in a turn the gaze recentres and the camera
    then turns with the body, as a fixed camera does; stabilisation resumes when
    the class is no longer ``turn``. ``turn_camera: stabilise`` keeps the camera
    stabilised in the turn instead (follow_k is still off, so the body turns away
    from the camera's heading at the turn law's rate, and the camera recentres when
    it passes ``range_rad``): a camera turning with the body at the corner law's
    0.5-1 rad/s, with no sense/act and no derotation, reads tau 0.2-0.8 s where the
    truth is 5-15 s, so the class stayed ``turn`` and the body spun (S world, seed 0,
    3 rad).

    ``act_phase: recentre`` (sense/act only): the act phase's frames are not sensed,
    so the camera swings back to the body's heading in it and is stabilised through
    the next sense window; each window then starts on the body's heading as a fixed
    camera's does, and its balance measures the body's heading (``follow_k: 0``).
    With ``supervisor.sense_act.steer: spread`` the body keeps turning while sensing.
    """

    enabled: bool = Field(False, description="steer the camera's pan joint (needs one)")
    source: Literal["auto", "motion", "command"] = Field(
        "motion", description="the body yaw rate to cancel"
    )
    range_rad: float = Field(
        0.9, gt=0.0, description="recentre when the pan passes this (inside the joint's range)"
    )
    recentre_rate_rad_s: float = Field(1.5, gt=0.0, description="how fast the camera recentres")
    straight_rad_s: float = Field(
        0.03, ge=0.0, description="a body turning slower than this drives straight"
    )
    settle_s: float = Field(
        0.5, ge=0.0, description="straight this long between manoeuvres: recentre"
    )
    deadband_rad: float = Field(0.02, ge=0.0, description="closer to centre: no recentring")
    follow_k: float = Field(
        1.0,
        ge=0.0,
        description="u += this x pan (1/s): the body turns to where the camera looks",
    )
    turn_with_body: bool = Field(
        True,
        description="in a turn (class 'turn'): recentre and turn with the body, no follow_k",
    )
    turn_camera: Literal["body", "stabilise"] = Field(
        "body",
        description="turn_with_body: the camera in a turn, recentred and turning with the"
        " body, or still stabilised (follow_k off; recentred at range_rad)",
    )
    handling: Literal["discard", "derotate"] = Field(
        "discard", description="the recentring frames' flow: hold the last decision, or derotate"
    )
    act_phase: Literal["stabilise", "recentre"] = Field(
        "stabilise",
        description="under sense/act: keep stabilising in act phases, or recentre then turn"
        " with the body (each sense window then starts on the body's heading; its"
        " frames are sense/act's discarded ones)",
    )
