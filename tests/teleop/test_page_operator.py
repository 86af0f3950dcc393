"""The Playwright operator records a demonstration through the real page (real server, real
headless Chromium, real physics), keyboard only: the saved file passes verify, is trimmed,
and took no more key sequences than the goal."""

from __future__ import annotations

from pathlib import Path

import pytest

from collector.page_operator.cli import PageRecordingConfig, record_page_demos
from collector.recording.reader import open_recording
from collector.recording.verify import verify_recording

ACTION_GOAL = 8  # drags or key sequences of the scoop, from the start pose to the stop


@pytest.mark.browser
def test_the_operator_records_a_trimmed_scoop_through_the_page(tmp_path: Path) -> None:
    # Faster than the operator's default slow motion: the test checks the path through the
    # page, not the demo's pace.
    config = PageRecordingConfig(
        tmp_path, episodes=1, positions=("P1",), food_pieces=30, sim_speed=0.25
    )
    (demo,) = record_page_demos(config)
    report = verify_recording(demo.path)
    assert report.ok, report.problems
    with open_recording(demo.path) as recording:
        assert 0 < len(recording) < demo.frames_at_stop
    assert demo.actions <= ACTION_GOAL
    assert not demo.refused
