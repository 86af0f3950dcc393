"""The cup's orientation as a person scooping thinks of it: heading, tilt and roll.

Table frame = world frame: origin at the robot base on the table top, +x the robot's right,
+y away from the robot (in front of it), +z up. The cup frame (`collector.sim.spoon`) has +y
along the cup from its back to its tip, +z the floor normal into the cup, +x across.

- heading_rad: where the cup's tip points, seen from above, `atan2(y, x)` of its long axis;
  -90° points it at the robot (the start pose).
- pitch_rad: the tilt, the long axis below the horizontal, positive tip down (the scripted
  expert's convention). It turns the cup about the lateral axis, horizontal and across the
  heading, so tilting never changes the heading.
- roll_rad: a turn about the cup's long axis, positive turning the floor normal towards the
  cup's +x side.

The angles degenerate with the long axis vertical (pitch ±90°), which the workspace's tilt
limits keep away from.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class CupAngles:
    heading_rad: float
    pitch_rad: float
    roll_rad: float


def cup_rotation_along(direction_xy: np.ndarray, pitch_rad: float) -> np.ndarray:
    """3x3 world rotation of the unrolled cup frame with its long axis over the horizontal
    `direction_xy` (any length), tilted to `pitch_rad`; columns: cup x, y, z in the world."""
    heading = np.array([direction_xy[0], direction_xy[1], 0.0])
    heading /= np.linalg.norm(heading)
    long_axis = np.cos(pitch_rad) * heading - np.sin(pitch_rad) * UP
    normal = np.sin(pitch_rad) * heading + np.cos(pitch_rad) * UP
    return np.column_stack([np.cross(long_axis, normal), long_axis, normal])


def cup_rotation(angles: CupAngles) -> np.ndarray:
    """3x3 world rotation of the cup frame (columns: cup x, y, z in the world)."""
    heading_xy = np.array([np.cos(angles.heading_rad), np.sin(angles.heading_rad)])
    lateral, long_axis, normal = cup_rotation_along(heading_xy, angles.pitch_rad).T
    cos_r, sin_r = np.cos(angles.roll_rad), np.sin(angles.roll_rad)
    return np.column_stack(
        [cos_r * lateral - sin_r * normal, long_axis, sin_r * lateral + cos_r * normal]
    )


def cup_angles(rot: np.ndarray) -> CupAngles:
    """The heading, pitch and roll of a cup rotation (inverse of `cup_rotation`)."""
    rot = np.asarray(rot, dtype=float)
    long_axis = rot[:, 1]
    pitch_rad = float(np.arcsin(np.clip(-long_axis[2], -1.0, 1.0)))
    heading_rad = float(np.arctan2(long_axis[1], long_axis[0]))
    unrolled = cup_rotation(CupAngles(heading_rad, pitch_rad, 0.0))
    roll = unrolled.T @ rot  # a turn about y: [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return CupAngles(heading_rad, pitch_rad, float(np.arctan2(roll[0, 2], roll[0, 0])))


def with_pitch(rot: np.ndarray, pitch_rad: float) -> np.ndarray:
    """`rot` tilted to `pitch_rad`, its heading and roll kept."""
    angles = cup_angles(rot)
    return cup_rotation(CupAngles(angles.heading_rad, pitch_rad, angles.roll_rad))


def turned(angles: CupAngles, angle: str, delta_rad: float) -> CupAngles:
    """`angles` with one of them ("heading_rad", "pitch_rad", "roll_rad") turned further."""
    return dataclasses.replace(angles, **{angle: getattr(angles, angle) + delta_rad})
