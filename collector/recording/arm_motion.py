"""Where the arm of a recording moves and where it stands still, from its joints alone.

The arm stands still over a run of frames while every joint stays within
`ARM_STILL_TOLERANCE_RAD` of where it stands at one end of the run: 1 mrad, under a
millimetre at the spoon (the cup centre is at most ~0.9 m from any joint), above the servos'
own settling. The still start is the frames before the arm first moves away from its first
frame; the idle tail is the frames at the end that stay within the tolerance of the last one,
the arm held or drifting to rest after the demonstration.
"""

from __future__ import annotations

import numpy as np

ARM_STILL_TOLERANCE_RAD = 1e-3


def moved(joints_rad: np.ndarray, reference_rad: np.ndarray) -> bool:
    """Whether a joint vector is farther than the tolerance from `reference_rad` on any joint."""
    offset = np.abs(np.asarray(joints_rad, dtype=float) - np.asarray(reference_rad, dtype=float))
    return bool(offset.max() > ARM_STILL_TOLERANCE_RAD)


def first_motion_frame(joints_rad: np.ndarray) -> int | None:
    """The first frame of (frames, joints) where the arm has moved from frame 0; None when
    it never moves."""
    joints = np.asarray(joints_rad, dtype=float)
    if len(joints) == 0:
        return None
    away = np.abs(joints - joints[0]).max(axis=1) > ARM_STILL_TOLERANCE_RAD
    moving = np.flatnonzero(away)
    return int(moving[0]) if moving.size else None


def idle_tail_start(joints_rad: np.ndarray) -> int:
    """The first frame of the idle tail: every frame from it on is within the tolerance of
    the last frame. The last frame itself when the arm moves up to the end; 0 when it never
    moves; 0 for no frames."""
    joints = np.asarray(joints_rad, dtype=float)
    if len(joints) == 0:
        return 0
    away = np.abs(joints - joints[-1]).max(axis=1) > ARM_STILL_TOLERANCE_RAD
    moving = np.flatnonzero(away)
    return int(moving[-1]) + 1 if moving.size else 0


def still_share(joints_rad: np.ndarray) -> float:
    """The share of consecutive frame pairs of (frames, joints) between which no joint moves
    by more than the tolerance: how much of a demonstration stands still. 0 for under two
    frames."""
    joints = np.asarray(joints_rad, dtype=float)
    if len(joints) < 2:
        return 0.0
    steps = np.abs(np.diff(joints, axis=0)).max(axis=1)
    return float(np.mean(steps <= ARM_STILL_TOLERANCE_RAD))


def pause_frames(joints_rad: np.ndarray) -> int:
    """How many consecutive frame pairs of (frames, joints) between the still start and the
    idle tail have no joint moving by more than the tolerance: the arm stopping inside the
    demonstration, which a policy trained on it learns to do too. 0 when it never moves."""
    joints = np.asarray(joints_rad, dtype=float)
    first = first_motion_frame(joints)
    if first is None:
        return 0
    steps = np.abs(np.diff(joints[first - 1 : idle_tail_start(joints)], axis=0)).max(axis=1)
    return int(np.sum(steps <= ARM_STILL_TOLERANCE_RAD))
