"""Where a joint sequence moves and stands still (`collector.recording.arm_motion`)."""

from __future__ import annotations

import numpy as np
import pytest

from collector.recording.arm_motion import (
    ARM_STILL_TOLERANCE_RAD,
    first_motion_frame,
    idle_tail_start,
    moved,
    pause_frames,
    still_share,
)


def scoop_joints() -> np.ndarray:
    """10 still frames, 20 moving, then 15 settling by less than the tolerance in all."""
    still = np.zeros((10, 6))
    motion = np.linspace(0.0, 0.5, 21)[1:, None] * np.ones(6)
    settle = 0.5 + 0.4 * ARM_STILL_TOLERANCE_RAD * np.exp(-np.arange(1, 16))[:, None] * np.ones(6)
    return np.vstack([still, motion, settle])


def test_the_still_start_ends_at_the_first_frame_past_the_tolerance() -> None:
    joints = scoop_joints()
    assert first_motion_frame(joints) == 10
    creeping = np.zeros((20, 6))
    creeping[:, 2] = np.arange(20) * 0.4 * ARM_STILL_TOLERANCE_RAD  # passes it at frame 3
    assert first_motion_frame(creeping) == 3
    assert first_motion_frame(np.zeros((5, 6))) is None
    assert first_motion_frame(np.zeros((0, 6))) is None


def test_the_idle_tail_is_what_stays_near_the_last_frame() -> None:
    joints = scoop_joints()
    assert idle_tail_start(joints) == 29  # the last moving frame reaches the rest pose
    assert idle_tail_start(np.zeros((5, 6))) == 0
    moving_to_the_end = np.linspace(0, 1, 8)[:, None] * np.ones(6)
    assert idle_tail_start(moving_to_the_end) == 7


def test_moved_compares_every_joint_with_the_tolerance() -> None:
    reference = np.zeros(6)
    just_within = np.array([0, 0, 0, 0, ARM_STILL_TOLERANCE_RAD, 0])
    assert not moved(just_within, reference)
    assert moved(-1.5 * just_within, reference)


def test_the_still_share_counts_frame_steps_where_no_joint_moves() -> None:
    joints = scoop_joints()  # 9 still steps, 20 moving, 15 settling within the tolerance
    assert still_share(joints) == pytest.approx(24 / 44)
    stop_and_go = np.repeat(np.arange(5) * 0.1, 4)[:, None] * np.ones(6)  # 4 frames a step
    assert still_share(stop_and_go) == pytest.approx(15 / 19)
    assert still_share(np.zeros((1, 6))) == 0.0


def test_pauses_are_the_still_steps_between_the_first_motion_and_the_idle_tail() -> None:
    assert pause_frames(scoop_joints()) == 0  # still start and idle tail do not count
    joints = scoop_joints()
    paused = np.vstack([joints[:20], np.repeat(joints[20:21], 6, axis=0), joints[21:]])
    assert pause_frames(paused) == 5  # the arm held for 5 frame steps halfway through
    stop_and_go = np.repeat(np.arange(5) * 0.1, 4)[:, None] * np.ones(6)  # 4 frames a step
    assert pause_frames(stop_and_go) == 9  # 3 held steps at each of the middle 3 stops
    assert pause_frames(np.zeros((5, 6))) == 0
