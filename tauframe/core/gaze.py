"""The gaze: steering a camera pan joint so the camera does not rotate with the body.

Why: rotation adds image flow that carries no depth, and |r| / |dr/dt| reads it
as approach (docs/fig5.md: 58.7 % median tau error while turning at 0.15 rad/s).
Sense/act avoids rotation by not steering while it senses; derotation removes it
in software with a gyro, which is only as good as the gyro's rate and its
timing. A pan joint that turns the camera by -yaw rate removes it optically:
the camera's heading stays fixed in the world while the body turns, so the
body may steer continuously.

Why a core component and not a stage kind: the gaze is a control loop between
the supervisor's decision (the u about to be sent, whether a manoeuvre is under
way) and the platform's joint; it also gates what the supervisor sees (the
frames whose flow saw a recentring). A stage kind is an interchangeable
algorithm with one protocol method on frozen data; the gaze law has one
obvious form and needs the loop's order, so it lives beside the supervisor,
configured by the core ``gaze`` section (tauframe/config/gaze.py), and a
platform opts in with ``pan_joint = True`` and ``aim(CameraAim)``.

Each frame, after the supervisor: the body's yaw rate for the next interval
(``source``) sets the feed-forward rate -w; the target angle is the encoder's
angle plus that rate over the interval. A camera past ``range_rad``, or one off
centre after the body has driven straight for ``settle_s`` (between
manoeuvres), is swung back at ``recentre_rate_rad_s`` instead; that motion is
rotation the camera really makes, so the frame after it is flagged for the
pipeline to discard (the last decision is held) unless ``handling: derotate``
leaves it to the tau stage (the platform's omega includes the pan rate).
The camera's heading relative to the body (the encoder's angle) is what steering
laws in the body's frame need: the supervisor passes it as
``state.extras["camera_pan"]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from tauframe.config.settings import GazeConfig
from tauframe.core.types import CameraAim, Command, Motion


@dataclass(frozen=True)
class GazeState:
    """What the gaze did at a frame, for the run log: the camera's heading relative
    to the body (rad, left positive), the rate commanded for the next interval, the
    mode (``stabilise``, ``recentre``, ``hold``, ``turn``), and whether this frame's flow saw a
    recentring (``discard``)."""

    pan: float
    rate: float
    mode: str
    discard: bool


class Gaze:
    def __init__(self, config: GazeConfig) -> None:
        self.config = config
        self._t: float | None = None
        self._dt = 0.0
        self._pan = 0.0  # the encoder's angle, or the gaze's own integration without one
        self._straight_since: float | None = None
        self._recentring = False  # the last aim included a recentring motion
        self._recentre_to_centre = False
        self._u_prev: float | None = None  # the u sent before the last frame

    @property
    def pan(self) -> float:
        """The camera's heading relative to the body (rad) at the last frame."""
        return self._pan

    def observe(self, t: float, motion: Motion | None) -> bool:
        """Update from this frame's measurement; True when the flow that ended at this
        frame saw a recentring (to be discarded under ``handling: discard``)."""
        if self._t is not None and t > self._t:
            self._dt = t - self._t
        self._t = t
        if motion is not None and motion.pan is not None:
            self._pan = float(motion.pan)
        return self._recentring and self.config.handling == "discard"

    def _body_rate(self, command: Command, motion: Motion | None) -> float:
        """The yaw rate expected over the next interval. ``auto``: the u just sent
        plus the slip the gyro measured on the last one (measured - its u): exact
        for a kinematic body, and a skidding one is corrected a frame late instead of
        the whole rate being a frame late."""
        src = self.config.source
        measured = None if motion is None else motion.yaw_rate
        u = float(command.u)
        u_prev, self._u_prev = self._u_prev, u
        if src == "command" or measured is None:
            return u
        if src == "motion":
            return float(measured)
        return u + (float(measured) - u_prev if u_prev is not None else 0.0)

    def steer(self, command: Command, env: str = "") -> Command:
        """The law's command in the body's frame: u plus ``follow_k`` x the camera's
        relative heading, so the body turns towards where the stabilised camera
        looks (the laws balanced a view that, rigidly mounted, turned with the body)."""
        k = self.config.follow_k
        if k == 0.0 or command.v == 0.0 or self._turning(env):
            return command
        return replace(command, u=float(command.u) + k * self._pan)

    def _turning(self, env: str) -> bool:
        return self.config.turn_with_body and env == "turn"

    def aim(
        self, t: float, command: Command, motion: Motion | None, env: str = ""
    ) -> tuple[CameraAim, str]:
        """The pan command for the interval after the command ``command`` was sent,
        in the supervisor's class ``env``."""
        c = self.config
        w = self._body_rate(command, motion)  # also on act frames: it keeps the last u
        if c.act_phase == "recentre" and command.phase == "act":
            return self._between_windows()
        with_body = self._turning(env) and c.turn_camera == "body"
        if with_body:
            w = 0.0  # in a corner the camera turns with the body (after recentring)
            self._recentre_to_centre = abs(self._pan) > c.deadband_rad
        if abs(w) <= c.straight_rad_s and abs(float(command.u)) <= c.straight_rad_s:
            if self._straight_since is None:
                self._straight_since = t
        else:
            self._straight_since = None
        settled = self._straight_since is not None and t - self._straight_since >= c.settle_s
        if abs(self._pan) > c.range_rad:
            self._recentre_to_centre = True  # past the soft limit: all the way back
        if self._recentre_to_centre and abs(self._pan) <= c.deadband_rad:
            self._recentre_to_centre = False
        recentre = self._recentre_to_centre or (settled and abs(self._pan) > c.deadband_rad)
        dt = self._dt if self._dt > 0 else 0.0
        rate = -w
        mode = "stabilise"
        if recentre:
            rate = self._recentre_rate(dt)
            mode = "recentre"
        elif with_body:
            mode = "turn"
        elif settled:
            mode = "hold"
        self._recentring = recentre
        angle = self._pan + rate * dt if dt > 0 else None
        return CameraAim(rate, angle), mode

    def _between_windows(self) -> tuple[CameraAim, str]:
        """``act_phase: recentre``: an act phase's frames are not sensed, so the
        camera swings back to the body's heading (no overshoot) and then turns with
        it; the next sense window starts on the body's heading, as a fixed camera's
        does, and its balance measures the body's heading (no ``follow_k`` needed).
        No frame is flagged: sense/act leaves these frames and the window's leading
        ``discard`` out by itself."""
        c, dt = self.config, self._dt if self._dt > 0 else 0.0
        self._straight_since, self._recentre_to_centre, self._recentring = None, False, False
        if abs(self._pan) <= c.deadband_rad:
            return CameraAim(0.0, 0.0 if dt > 0 else None), "turn"
        rate = self._recentre_rate(dt)
        return CameraAim(rate, self._pan + rate * dt if dt > 0 else None), "recentre"

    def _recentre_rate(self, dt: float) -> float:
        """The pan rate that swings the camera back to the body's heading: it stops
        stabilising, so the camera turns with the body meanwhile, and it moves no
        faster than the pan is off (no overshoot past centre in one interval)."""
        rate = -math.copysign(self.config.recentre_rate_rad_s, self._pan)
        if dt > 0 and abs(rate) * dt > abs(self._pan):
            rate = -self._pan / dt
        return rate
