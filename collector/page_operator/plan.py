"""The scoop as a few key sequences: where the scripted expert's cup goes, in jog steps.

The cup's heading stays where the page starts it (turning is off by default), so the drag
runs along the cup's own long axis: the expert's waypoints are planned for that drag
direction (`ScoopParams.heading_offset_rad`), then each leg becomes the presses of one jog
key, rounded to whole steps. A key sequence is several presses of one key at one jog step;
the keys move along the table axes, so the approach takes one sequence per axis. Every leg
takes the coarse step; the legs through the air (over the bowl, tilting in, down to above
the rim) take the fast jog speed, the rest (into the food, the drag, the tip-up, the lift)
the default one. The page goes through the presses without stopping between them, and the
operator changes the speed once, above the rim, with the page's speed key (and a read of
the real-time factor, in which the queued air steps may run out).

Whole coarse steps miss the expert's points by up to half a step (1 cm). Along the drag
line that matters at the far wall: the expert enters 3-7 mm inside it, so an approach
rounded past its entry point puts the cup into the wall, where the scoop fails. The
approach along the drag axis therefore rounds towards the bowl's centre (never past the
entry point), and the drag counts its presses from where the cup enters.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from collector.expert.scoop import ScoopParams, drag_direction, scoop_waypoints
from collector.sim.cup_frame import cup_angles
from collector.sim.scene import Scene
from collector.teleop.jog import (
    DEFAULT_JOG_SPEED,
    JOG_SPEEDS,
    JOG_STEPS,
    Jog,
    JogAxis,
    JogSpeed,
    JogStep,
)


@dataclass(frozen=True)
class KeySequence:
    """`presses` presses of one jog key at `step`, gone through at `speed`."""

    jog: Jog
    step: JogStep
    speed: JogSpeed
    presses: int
    what: str


@dataclass(frozen=True)
class ScoopJogs:
    """The jog steps and speeds of the legs."""

    step: JogStep = JOG_STEPS[-1]
    air_speed: JogSpeed = JOG_SPEEDS[-1]  # over the bowl, tilt in, down to above the rim
    food_speed: JogSpeed = DEFAULT_JOG_SPEED  # into the food, the drag, the tip-up, the lift


def along_heading(scene: Scene, heading_rad: float, params: ScoopParams) -> ScoopParams:
    """`params` turned so the expert's drag runs along the cup's heading."""
    towards_robot = -scene.bowl_xy_m
    offset_rad = heading_rad - float(np.arctan2(towards_robot[1], towards_robot[0]))
    offset_rad = float(np.angle(np.exp(1j * offset_rad)))
    return ScoopParams(**{**params.__dict__, "heading_offset_rad": offset_rad})


# Per horizontal table axis (0: x, 1: y): its jog axis and the keys that move the cup along
# it, plus and minus.
_HORIZONTAL_JOGS: tuple[tuple[JogAxis, Jog, Jog], ...] = (
    (JogAxis.X, Jog.RIGHT, Jog.LEFT),
    (JogAxis.Y, Jog.AWAY, Jog.TOWARDS),
)


def _sequence(
    delta: float,
    step: JogStep,
    speed: JogSpeed,
    plus: Jog,
    minus: Jog,
    what: str,
    rounding: Callable[[float], float] = round,
) -> list[KeySequence]:
    """Presses of `plus` (or `minus`, for a negative count) that go `delta`: metres for a
    table axis, radians for the tilt; `rounding` turns the signed count of steps into a
    whole one (nearest by default)."""
    count = int(rounding(delta / (step.angle_rad if plus.axis.turns else step.length_m)))
    if count == 0:
        return []
    return [KeySequence(plus if count > 0 else minus, step, speed, abs(count), what)]


def _travel_m(sequences: list[KeySequence], axis: JogAxis) -> float:
    """How far `sequences` move the cup along the table axis `axis`."""
    return sum(s.jog.sign * s.presses * s.step.length_m for s in sequences if s.jog.axis is axis)


def scoop_sequences(
    scene: Scene,
    start_pos_m: np.ndarray,
    start_rot: np.ndarray,
    params: ScoopParams | None = None,
    jogs: ScoopJogs | None = None,
) -> list[KeySequence]:
    """The key sequences from the cup at (`start_pos_m`, `start_rot`) through the expert's
    scoop of `scene`'s bowl: over the entry point, tilt, down to above the rim, into the
    food, drag, tip up, lift."""
    jogs = jogs or ScoopJogs()
    start = cup_angles(start_rot)
    params = along_heading(scene, start.heading_rad, params or ScoopParams())
    approach, low, drag_end, tipped, lift, _hold = scoop_waypoints(scene, params)
    d = drag_direction(scene, params)
    drag_axis = int(np.argmax(np.abs(d)))
    drag_jog_axis, *along = _HORIZONTAL_JOGS[drag_axis]
    air, food = (jogs.step, jogs.air_speed), (jogs.step, jogs.food_speed)
    tilt, height = (Jog.TIP_DOWN, Jog.TIP_UP), (Jog.UP, Jog.DOWN)
    # Along the drag axis the approach stops short of the entry point, never past it.
    inwards = np.ceil if d[drag_axis] > 0 else np.floor
    over = [
        sequence
        for axis, (_jog_axis, *keys) in enumerate(_HORIZONTAL_JOGS)
        for sequence in _sequence(
            approach.pos_m[axis] - start_pos_m[axis],
            *air,
            *keys,
            "over",
            inwards if axis == drag_axis else round,
        )
    ]
    entry_m = start_pos_m[drag_axis] + _travel_m(over, drag_jog_axis)
    down = _sequence(approach.pos_m[2] - start_pos_m[2], *air, *height, "down")
    above_z_m = start_pos_m[2] + _travel_m(down, JogAxis.Z)
    return [
        *over,
        *_sequence(approach.pitch_rad - start.pitch_rad, *air, *tilt, "tilt in"),
        *down,
        *_sequence(low.pos_m[2] - above_z_m, *food, *height, "enter"),
        *_sequence(drag_end.pos_m[drag_axis] - entry_m, *food, *along, "drag"),
        *_sequence(tipped.pitch_rad - approach.pitch_rad, *food, *tilt, "tip up"),
        *_sequence(lift.pos_m[2] - low.pos_m[2], *food, *height, "lift"),
    ]
