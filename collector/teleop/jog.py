"""Keyboard jog: each key press moves the cup's goal one step along a table axis, or turns it
one step of tilt (or of heading, or of roll, when those are enabled).

The keys are ones viser leaves free (W A S D Q E and the arrows move its camera, the episode
shortcuts take R K X G N U 1 7 0): the translation keys sit as on a numeric keypad seen from
behind the robot (8 away from it, 2 towards it, 4 to its left, 6 to its right, 9 up, 3 down).
A jog that would break a limit is refused, not clamped, so one press is always one whole step.
Four more keys move the jog step (Y larger, H smaller) and speed (P faster, L slower) one notch,
each pair one above the other, so a person changes them without leaving the keyboard and the
arm keeps going through its queue meanwhile.

Presses queue: the arm goes through the queued steps in order at the page's jog speed, without
stopping between them, so tapping a key moves the spoon at a steady speed, as a teach
pendant's jog does, and a demonstration recorded with the keys keeps moving. The arm runs at
most `MAX_JOG_LEAD_S` behind the keys: a press beyond that is refused, so a held key (the
keyboard's auto-repeat) stops the arm soon after it is let go.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from collector.sim.cup_frame import cup_angles, cup_rotation, turned


class JogAxis(enum.Enum):
    X = "x"  # the robot's right
    Y = "y"  # away from the robot
    Z = "z"  # up
    PITCH = "tilt"
    HEADING = "heading"
    ROLL = "roll"

    @property
    def turns(self) -> bool:
        """The axis is an angle of the cup, not a table axis."""
        return self in (JogAxis.PITCH, JogAxis.HEADING, JogAxis.ROLL)


class Jog(enum.Enum):
    """One key's step: its label, viser hotkey, axis and sign."""

    AWAY = ("away from the robot", "8", JogAxis.Y, 1)
    TOWARDS = ("towards the robot", "2", JogAxis.Y, -1)
    LEFT = ("to the robot's left", "4", JogAxis.X, -1)
    RIGHT = ("to the robot's right", "6", JogAxis.X, 1)
    UP = ("up", "9", JogAxis.Z, 1)
    DOWN = ("down", "3", JogAxis.Z, -1)
    TIP_DOWN = ("tilt: tip down (dig in)", "I", JogAxis.PITCH, 1)
    TIP_UP = ("tilt: tip up (lift out)", "O", JogAxis.PITCH, -1)
    TURN_LEFT = ("turn: counter-clockwise from above", "Z", JogAxis.HEADING, 1)
    TURN_RIGHT = ("turn: clockwise from above", "C", JogAxis.HEADING, -1)
    ROLL_POSITIVE = ("roll: floor towards the cup's +x", "V", JogAxis.ROLL, 1)
    ROLL_NEGATIVE = ("roll: floor towards the cup's -x", "B", JogAxis.ROLL, -1)

    def __init__(self, label: str, hotkey: str, axis: JogAxis, sign: int) -> None:
        self.label = label
        self.hotkey = hotkey
        self.axis = axis
        self.sign = sign


@dataclass(frozen=True)
class JogStep:
    """How far one press moves: along a table axis, and turns."""

    length_m: float
    angle_rad: float

    @property
    def label(self) -> str:
        length = (
            f"{self.length_m * 1e3:g} mm" if self.length_m < 0.01 else f"{self.length_m * 1e2:g} cm"
        )
        return f"{length} / {np.rad2deg(self.angle_rad):g}°"


JOG_STEPS: tuple[JogStep, ...] = (
    JogStep(0.002, float(np.deg2rad(1.0))),
    JogStep(0.005, float(np.deg2rad(2.0))),
    JogStep(0.01, float(np.deg2rad(5.0))),
    JogStep(0.02, float(np.deg2rad(10.0))),
)
DEFAULT_JOG_STEP = JOG_STEPS[2]


@dataclass(frozen=True)
class JogSpeed:
    """How fast the arm goes through the queued steps: along the table, and turning."""

    speed_m_s: float
    angular_speed_rad_s: float

    @property
    def label(self) -> str:
        return f"{self.speed_m_s * 1e2:g} cm/s / {np.rad2deg(self.angular_speed_rad_s):g}°/s"

    def duration_s(self, jog: Jog, step: JogStep) -> float:
        """How long one `step` of `jog` takes at this speed."""
        if jog.axis.turns:
            return step.angle_rad / self.angular_speed_rad_s
        return step.length_m / self.speed_m_s


JOG_SPEEDS: tuple[JogSpeed, ...] = (
    JogSpeed(0.02, float(np.deg2rad(10.0))),
    JogSpeed(0.05, float(np.deg2rad(25.0))),
    JogSpeed(0.10, float(np.deg2rad(50.0))),
    JogSpeed(0.20, float(np.deg2rad(60.0))),
)
DEFAULT_JOG_SPEED = JOG_SPEEDS[1]  # about the scripted expert's speed through the food
MAX_JOG_LEAD_S = 2.0  # the most queued motion, at its jog speed, a press may add to


class JogChange(enum.Enum):
    """A key that moves the jog step or speed one notch: its label, viser hotkey, which
    setting ("step" or "speed") and which way."""

    LARGER_STEP = ("larger jog step", "Y", "step", 1)
    SMALLER_STEP = ("smaller jog step", "H", "step", -1)
    FASTER = ("faster jog speed", "P", "speed", 1)
    SLOWER = ("slower jog speed", "L", "speed", -1)

    def __init__(self, label: str, hotkey: str, setting: str, sign: int) -> None:
        self.label = label
        self.hotkey = hotkey
        self.setting = setting
        self.sign = sign

    @property
    def choices(self) -> tuple[JogStep, ...] | tuple[JogSpeed, ...]:
        """The setting's notches, smallest first."""
        return JOG_STEPS if self.setting == "step" else JOG_SPEEDS


_TABLE_AXES = {JogAxis.X: 0, JogAxis.Y: 1, JogAxis.Z: 2}
_ANGLES = {JogAxis.PITCH: "pitch_rad", JogAxis.HEADING: "heading_rad", JogAxis.ROLL: "roll_rad"}


def jogged_pose(
    jog: Jog, step: JogStep, pos_m: np.ndarray, rot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The cup pose one `step` of `jog` from (`pos_m`, `rot`): a translation along a table
    (world) axis leaves the rotation as it is; a turn changes one of the cup's angles."""
    pos = np.asarray(pos_m, dtype=float).copy()
    if jog.axis in _TABLE_AXES:
        pos[_TABLE_AXES[jog.axis]] += jog.sign * step.length_m
        return pos, np.asarray(rot, dtype=float).copy()
    angles = turned(cup_angles(rot), _ANGLES[jog.axis], jog.sign * step.angle_rad)
    return pos, cup_rotation(angles)
