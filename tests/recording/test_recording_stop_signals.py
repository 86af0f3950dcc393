"""Stop signals wait for the frame being written, so an interrupted file stays paired."""

from __future__ import annotations

import os
import signal

import pytest

from collector.recording.stop_signals import atomic_against_stop_signals, handle_stop_signals
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from tests.recording_helpers import gradient_rgb, ground_truth, writer_config


def test_a_stop_signal_waits_for_the_end_of_the_atomic_block():
    steps = []
    with pytest.raises(SystemExit) as exit_info, handle_stop_signals():
        with atomic_against_stop_signals():
            os.kill(os.getpid(), signal.SIGTERM)
            steps.append("after the signal")
        steps.append("after the block")
    assert steps == ["after the signal"]
    assert exit_info.value.code == 128 + signal.SIGTERM


def test_the_previous_handlers_come_back():
    before = signal.getsignal(signal.SIGTERM)
    with handle_stop_signals():
        assert signal.getsignal(signal.SIGTERM) is not before
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_sigterm_between_the_messages_of_a_frame_still_writes_the_whole_frame(
    tmp_path, monkeypatch
):
    with (
        pytest.raises(SystemExit),
        handle_stop_signals(),
        EpisodeWriter(writer_config(tmp_path)) as writer,
    ):
        writer.write_frame(0, rgb=gradient_rgb(0), **ground_truth(0))
        add_message = writer._mcap.add_message

        def add_message_then_sigterm(**message):
            add_message(**message)
            os.kill(os.getpid(), signal.SIGTERM)

        monkeypatch.setattr(writer._mcap, "add_message", add_message_then_sigterm)
        writer.write_frame(1, rgb=gradient_rgb(1), **ground_truth(1))
    report = verify_recording(tmp_path / "episode.mcap")
    assert report.problems == () and report.frame_count == 2
