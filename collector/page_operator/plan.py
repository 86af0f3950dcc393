"""The scoop as a few key sequences: where the scripted expert's cup goes, in jog steps.

The cup's heading stays where the page starts it (turning is off by default), so the drag
runs along the cup's own long axis: the expert's waypoints are planned for that drag
direction (`ScoopParams.heading_offset_rad`), then each leg becomes the presses of one jog
key, rounded to whole steps. A key sequence is several presses of one key at one jog step;
the keys move along the table axes, so the approach takes one sequence per axis. As a
person would, every leg takes the coarse step but the drag through the food, which takes
the finer one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from collector.expert.scoop import ScoopParams, drag_direction, scoop_waypoints
from collector.sim.cup_frame import cup_angles
from collector.sim.scene import Scene
from collector.teleop.jog import JOG_STEPS, Jog, JogStep


@dataclass(frozen=True)
class KeySequence:
    """`presses` presses of one jog key at `step`, `interval_s` of simulated time apart (0: at
    once)."""

    jog: Jog
    step: JogStep
    presses: int
    interval_s: float
    what: str


@dataclass(frozen=True)
class ScoopPacing:
    """The jog steps, and the simulated seconds between presses of the legs that touch the
    food."""

    coarse_step: JogStep = JOG_STEPS[-1]  # over the bowl, tilt in, down into it, tip up, lift
    drag_step: JogStep = JOG_STEPS[-2]
    drag_interval_s: float = 0.3
    tilt_up_interval_s: float = 0.2
    lift_interval_s: float = 0.2


def along_heading(scene: Scene, heading_rad: float, params: ScoopParams) -> ScoopParams:
    """`params` turned so the expert's drag runs along the cup's heading."""
    towards_robot = -scene.bowl_xy_m
    offset_rad = heading_rad - float(np.arctan2(towards_robot[1], towards_robot[0]))
    offset_rad = float(np.angle(np.exp(1j * offset_rad)))
    return ScoopParams(**{**params.__dict__, "heading_offset_rad": offset_rad})


def _sequence(
    delta: float, step: JogStep, plus: Jog, minus: Jog, interval_s: float, what: str
) -> list[KeySequence]:
    """Presses of `plus` (or `minus`, for a negative `delta`) closest to `delta`: metres for
    a table axis, radians for the tilt."""
    presses = round(abs(delta) / (step.angle_rad if plus.axis.turns else step.length_m))
    if presses == 0:
        return []
    return [KeySequence(plus if delta > 0 else minus, step, presses, interval_s, what)]


def scoop_sequences(
    scene: Scene,
    start_pos_m: np.ndarray,
    start_rot: np.ndarray,
    params: ScoopParams | None = None,
    pacing: ScoopPacing | None = None,
) -> list[KeySequence]:
    """The key sequences from the cup at (`start_pos_m`, `start_rot`) through the expert's
    scoop of `scene`'s bowl: over the entry point, tilt, down to the floor, drag, tip up,
    lift."""
    pacing = pacing or ScoopPacing()
    start = cup_angles(start_rot)
    params = along_heading(scene, start.heading_rad, params or ScoopParams())
    approach, low, drag_end, tipped, lift, _hold = scoop_waypoints(scene, params)
    d = drag_direction(scene, params)
    drag_axis = int(np.argmax(np.abs(d)))
    along = (Jog.RIGHT, Jog.LEFT) if drag_axis == 0 else (Jog.AWAY, Jog.TOWARDS)
    coarse, fine = pacing.coarse_step, pacing.drag_step
    return [
        *_sequence(approach.pos_m[0] - start_pos_m[0], coarse, Jog.RIGHT, Jog.LEFT, 0, "over"),
        *_sequence(approach.pos_m[1] - start_pos_m[1], coarse, Jog.AWAY, Jog.TOWARDS, 0, "over"),
        *_sequence(
            approach.pitch_rad - start.pitch_rad, coarse, Jog.TIP_DOWN, Jog.TIP_UP, 0, "tilt in"
        ),
        *_sequence(low.pos_m[2] - start_pos_m[2], coarse, Jog.UP, Jog.DOWN, 0, "enter"),
        *_sequence(
            drag_end.pos_m[drag_axis] - low.pos_m[drag_axis],
            fine,
            *along,
            pacing.drag_interval_s,
            "drag",
        ),
        *_sequence(
            tipped.pitch_rad - approach.pitch_rad,
            coarse,
            Jog.TIP_DOWN,
            Jog.TIP_UP,
            pacing.tilt_up_interval_s,
            "tip up",
        ),
        *_sequence(
            lift.pos_m[2] - low.pos_m[2], coarse, Jog.UP, Jog.DOWN, pacing.lift_interval_s, "lift"
        ),
    ]
