"""Config models of the supervisor's memory across decisions (tauframe/core/manoeuvre.py):
the blind fallback and committed manoeuvres. Kept apart from settings.py, which
re-exports them, so each module stays one topic and under 400 lines.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from tauframe.config.base import Strict


class Blind(Strict):
    """What to do with no lateral cue (docs/control.md, "Blind").

    ``stop`` stops (a stopped robot sees no flow, so this ends the run safely).
    ``slow`` creeps straight at ``speed``, but only as far as the last readings before
    the loss showed free space (the nearest tau x the speed it was sensed at, less
    ``clearance_m``), then stops. ``recover`` creeps likewise, then rotates in place
    towards the side that was open by at least ``rotate_rad`` and until features are
    back, then creeps to measure tau again. Neither drives into what it last saw.
    """

    action: Literal["stop", "slow", "recover"] = "stop"
    speed: float = Field(0.1, ge=0.0, description="forward speed for 'slow' and 'recover'")
    clearance_m: float = Field(
        1.0, ge=0.0, description="stop creeping this far short of the nearest point last seen"
    )
    ahead: bool = Field(
        False,
        description="free space needs a reading on an inner ROI (the centre or the nearest"
        " of a side): an outer ROI sees the side, not the way ahead (true: no creep"
        " on a view of the side wall alone)",
    )
    wall_margin_m: float | None = Field(
        None,
        gt=0.0,
        description="no creep that comes within this of a wall a plane fit showed the robot"
        " heading into within wall_keep_s, tracked in odometry (tauframe/core/wallmemory.py);"
        " needs a measured heading; null: off",
    )
    wall_keep_s: float = Field(3.0, gt=0.0, description="how long such a wall is remembered")
    rotate_u: float = Field(0.5, gt=0.0, description="recover: turn rate in place, rad/s")
    rotate_rad: float = Field(
        0.8, gt=0.0, description="recover: rotate at least this far before creeping"
    )
    max_turn_rad: float | None = Field(
        None,
        gt=0.0,
        description="recover: never rotate farther than this from the heading the robot"
        " came along (at the start of the last manoeuvre, else of the run); there the"
        " rotation reverses, so a turn taken the wrong way is not carried on into the"
        " corridor it came from; null: off",
    )


class Commit(Strict):
    """A committed manoeuvre: once "turn" is classified, keep turning the same way
    (the direction is chosen once) until an exit condition holds (docs/control.md).

    Exit: the measured heading change reaches ``min_heading_rad`` (platforms with a
    yaw rate or odometry), or without one ``min_dwell_s`` has passed, and then the
    readings no longer say "turn" (the visual "corridor again" cue). ``max_heading_rad``
    and ``max_s`` end it unconditionally, so it cannot spin for ever.
    """

    enabled: bool = True
    min_u: float = Field(0.5, ge=0.0, description="weakest turn rate while committed, rad/s")
    min_heading_rad: float = Field(0.5, gt=0.0, description="measured turn before the exit")
    max_heading_rad: float = Field(2.8, gt=0.0, description="measured turn that ends it")
    min_dwell_s: float = Field(2.0, ge=0.0, description="without a measured yaw: least time")
    max_s: float = Field(15.0, gt=0.0, description="longest manoeuvre")
    stop_tau_s: float | None = Field(
        None, gt=0.0, description="an inner ROI below this while committed: turn in place"
    )
    prefer: Literal["left", "right"] | None = Field(
        None,
        description="a T's branch (both sides opened within tie_s); null: none asked, the"
        " readings decide there; also the way when no cue decides (null: left)",
    )
    open_rise: float | None = Field(
        0.6,
        gt=0.0,
        description="a side ROI's tau rising by this fraction between decisions: that side"
        " opened; remembered for memory_s, it chooses the direction; null: off",
    )
    memory_s: float = Field(6.0, gt=0.0, description="how long an opening is remembered")
    forget_open_s: float | None = Field(
        None,
        ge=0.0,
        description="an opening this old or older is forgotten when its side's outer ROI"
        " fits a wall on that side along the path (the wall did not end); null: kept",
    )
    continue_s: float = Field(
        3.0, ge=0.0, description="a turn within this of the last one's end: the same way"
    )
    tie_s: float = Field(
        1.5, ge=0.0, description="both sides opened within this of each other: a T (prefer)"
    )
    rise_max_turn_rad: float | None = Field(
        None,
        gt=0.0,
        description="a rise is an opening only if the measured heading changed less than"
        " this since the last decision (else the robot's own rotation moved the view)",
    )
    confirm_rise_s: float | None = Field(
        None,
        gt=0.0,
        description="a rise not taken (the heading changing, or a flat view) is an opening"
        " if, within this, a decision finds the other side's outer ROI alone along a wall"
        " (the along-wall cue); null: off",
    )
    reverse_min_m: float | None = Field(
        None,
        gt=0.0,
        description="within continue_s of the last turn's end and with less than this"
        " driven since, a single-side rule (one_side_fit, one_side_seen) does not turn"
        " the other way: the last turn's way is kept; null: off",
    )
    continue_max_rad: float | None = Field(
        None,
        gt=0.0,
        description="continue_s applies only to a last turn that got less than this far"
        " (a corner stopped short); a completed one is not carried into the next",
    )
    free_margin: float | None = Field(
        None,
        gt=0.0,
        lt=1.0,
        description="when the memory reads a T, mirrored taus differing by this fraction"
        " of their sum choose the side with more room instead of prefer",
    )
    free_level: bool = Field(
        False,
        description="with prefer set, free_margin reads the mirrored taus levelled for the"
        " heading's yaw from the wall ahead (its plane fits): a T met yawed reads farther"
        " on the side it is yawed towards, and that overruled the branch asked",
    )
    exit_windows: int = Field(
        1, ge=1, description="consecutive decisions not 'turn' (after the heading) that end it"
    )
    near_m: float | None = Field(
        None,
        gt=0.0,
        description="an inner ROI (centre, the nearest of each side) closer than this"
        " (tau x speed) starts a manoeuvre whatever the class: a wall at an angle",
    )
    exit_free_m: float | None = Field(
        None,
        gt=0.0,
        description="a decision counts towards the exit only if the inner ROIs (centre and"
        " the nearest of each side) show at least this much room ahead (tau x speed)",
    )
    exit_on: Literal["class", "room"] = Field(
        "class",
        description="what ends a manoeuvre once turned enough: class, exit_windows decisions"
        " not 'turn' (and exit_free_m); room, exit_windows decisions with exit_free_m of"
        " room ahead whatever the class (its turn hysteresis is in seconds, which a slow"
        " committed speed stretches into metres)",
    )
    speed: float | None = Field(
        None, ge=0.0, description="speed cap while committed (a slow body turns at low speed)"
    )
    approach_m: float | None = Field(
        None,
        gt=0.0,
        description="once 'turn' is classified, drive on straight until the inner ROIs see"
        " the wall ahead within this (tau x speed), then turn the way chosen at the"
        " classification (a corner read 4 m early was turned in place before its"
        " opening); null: at once",
    )
    exit_hysteresis: bool = Field(
        True,
        description="the class at a manoeuvre's end keeps the turn's exit threshold"
        " (classify.turn_exit_tau_s, 2.5 x turn_tau_s), so a turn whose exit saw room"
        " often began another at once; false: that class is judged afresh (turn_tau_s)",
    )
    approach_speed: float = Field(0.5, gt=0.0, description="speed cap while approaching, m/s")
    approach_open_m: float | None = Field(
        None,
        gt=0.0,
        description="an approach (approach_m) also ends once the robot has driven this far"
        " since the turn side was first seen to open (its outer ROI sees a wall end about"
        " 2.7 m before the robot reaches it): a corner sharper than 90 degrees opens long"
        " before its wall ahead comes within approach_m; null: off; no effect without"
        " approach_m",
    )
    approach_open_rad: float = Field(
        1.2,
        gt=0.0,
        description="the least heading change before a turn begun with approach_open_m's"
        " distance reached may end (instead of min_heading_rad or its fitted target): begun"
        " early, a 135 degree"
        " corner's turn saw room ahead after 0.4-0.5 rad, ended, and was turned back",
    )
    approach_continue: Literal["any", "short"] = Field(
        "any",
        description="which last turn, ended within continue_s, makes a new turn start at"
        " once without an approach: any, or only one that turned less than"
        " continue_max_rad (short: a corner stopped short; after a completed turn the"
        " next corner is approached like the first)",
    )
    approach_reckon: bool = Field(
        False,
        description="an approach whose inner ROIs go bare goes on while the room they last"
        " read, less the metres driven since, exceeds approach_m (sparse posters leave"
        " them bare 3 m from the wall ahead: turned there at once, a 3 m wide corner was"
        " turned 1.6 m early, into the end of its near wall); false: it starts at once",
    )
    approach_max_s: float = Field(8.0, gt=0.0, description="longest approach before turning")
    match_radius: float | None = Field(
        None,
        gt=0.0,
        le=1.0,
        description="scale the committed speed by the measured fraction of the commanded"
        " turn rate the body delivers, down to this fraction (a slipping body sweeps the"
        " commanded radius, not a wider one); null: off",
    )

    along_wall: bool = Field(
        False,
        description="choose the direction first away from the one side whose outer ROI"
        " fits a wall running along the path (its plane fit): that side is closed",
    )
    fit_target: bool = Field(
        False,
        description="a manoeuvre that starts with the wall it turns away from fitted"
        " (its plane fit) and converging may end once it has turned by that wall's"
        " vanishing bearing, if that is less than min_heading_rad: a wall met at an"
        " angle needs that turn, not a corner's",
    )

    @property
    def fallback_side(self) -> Literal["left", "right"]:
        """The way when no cue decides: ``prefer``, or left with none set."""
        return self.prefer or "left"

    @model_validator(mode="after")
    def _ordered(self) -> Commit:
        if self.exit_on == "room" and self.exit_free_m is None:
            raise ValueError("exit_on: room needs exit_free_m (the room that ends a manoeuvre)")
        if self.max_heading_rad <= self.min_heading_rad:
            raise ValueError(
                f"max_heading_rad ({self.max_heading_rad}) must exceed min_heading_rad"
                f" ({self.min_heading_rad})"
            )
        return self
