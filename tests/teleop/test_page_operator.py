"""The Playwright operator records a demonstration through the real page (real server, real
headless Chromium, real physics), keyboard only: the saved file passes verify, starts
just before the spoon first moves, took no more key sequences than the goal, keeps moving
(the page goes through the queued presses without stopping) and scooped."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from collector.page_operator.cli import PageRecordingConfig, record_page_demos
from collector.recording import contract
from collector.recording.arm_motion import first_motion_frame, still_share
from collector.recording.reader import open_recording
from collector.recording.verify import verify_recording

ACTION_GOAL = 8  # drags or key sequences of the scoop, from the start pose to the stop
# Of the kept frames, the share the arm stands still between: the still start and tail keep
# 1 s of the ~12 s; a press moving the goal at once (no queue) stood still between 73 %.
MAX_STILL_SHARE = 0.35


@pytest.mark.browser
def test_the_operator_records_a_trimmed_scoop_through_the_page(tmp_path: Path) -> None:
    # A small heap (30 pieces) for a faster physics; the scoop still has to carry one.
    config = PageRecordingConfig(
        tmp_path, episodes=1, positions=("P1",), food_pieces=30, sim_speed=0.25
    )
    (demo,) = record_page_demos(config)
    report = verify_recording(demo.path)
    assert report.ok, report.problems
    with open_recording(demo.path) as recording:
        assert 0 < len(recording) <= demo.frames_at_stop
        joints_rad = np.array([frame.joint_positions_rad for frame in recording.iter_frames()])
    still_start_frames = round(contract.STILL_START_S * contract.DEFAULT_CAMERA_HZ)
    assert first_motion_frame(joints_rad) <= still_start_frames + 1
    assert still_share(joints_rad) < MAX_STILL_SHARE
    assert demo.actions <= ACTION_GOAL
    assert not demo.refused
    assert demo.auto_score >= 0.7
