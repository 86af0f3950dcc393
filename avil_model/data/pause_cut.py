"""A teleoperator's pauses between moves, left out of stage 2's timeline.

A person teaching through the page moves the arm in sequences (a drag, a run of jog
keys), and between two of them the arm slows almost to a standstill before the next one
starts: page-recorded demonstrations dip below 0.1° per frame two or three times each, the
scripted expert's never (`collector.expert.scoop` does not rest between waypoints). The
head reads the last k joint vectors and learns to go on with the motion they show; where
the demonstrations themselves come to rest, a resting history is followed by rest in the
data, and `HistorySlowdown` cannot cure that. A policy trained on them stops where a
sequence ended in the demonstrations (above the rim, at the bottom of the descent) and
waits there until the trial times out.

Stage 2 can take each trajectory with those near-still frames left out: the frames keep
their order, the path is the demonstration's, the pauses are gone. Only frames between the
first and the last motion are left out: the start is `first_motion_frame`'s, the final
hold `final_hold`'s.
"""

from __future__ import annotations

import numpy as np


def paced_frames(joints_rad: np.ndarray, min_step_rad: float) -> np.ndarray:
    """The frames of (frames, 6) joints that stage 2 keeps, in order: every frame but those
    after the first and before the last step of at least `min_step_rad` (on some joint)
    whose own step to the next frame is smaller on every joint."""
    steps_rad = np.abs(np.diff(joints_rad, axis=0)).max(axis=1, initial=0.0)
    moving = np.flatnonzero(steps_rad >= min_step_rad)
    kept = np.ones(len(joints_rad), dtype=bool)
    if moving.size:
        between = np.arange(moving[0] + 1, moving[-1])
        kept[between] = steps_rad[between] >= min_step_rad
    return np.flatnonzero(kept)
