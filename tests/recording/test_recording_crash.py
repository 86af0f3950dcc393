"""A writer process killed mid-episode: SIGKILL leaves a partial file that recovery turns
into a recording missing at most the last 0.5 s; SIGTERM and SIGINT close the file cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from collector.recording import contract
from collector.recording.reader import open_recording
from collector.recording.recovery import recover_folder
from collector.recording.verify import verify_recording
from tests.recording_helpers import ground_truth

REPO_ROOT = Path(__file__).resolve().parents[2]
MAX_LOST_FRAMES = 15  # 0.5 s at 30 Hz
FRAMES_BEFORE_SIGNAL = 120

# Near-uniform frames of ~2 KiB: 30 of them fit a 64 KiB chunk, so only the writer's
# chunk-duration bound keeps a crash from losing a whole second.
WRITER_SCRIPT = """
import sys
from pathlib import Path

import numpy as np
from tests.recording_helpers import ground_truth, writer_config

from collector.recording.writer import EpisodeWriter
from collector.recording.stop_signals import handle_stop_signals

x_px = np.arange(320)[None, :, None]
with handle_stop_signals(), EpisodeWriter(writer_config(Path(sys.argv[1]))) as writer:
    index = 0
    while True:
        rgb = np.broadcast_to(100 + x_px // 64 + index % 20, (240, 320, 3)).astype(np.uint8)
        writer.write_frame(index, rgb=rgb, **ground_truth(index))
        print(index, flush=True)
        index += 1
"""


def run_writer_until_signal(folder: Path, signum: int) -> tuple[int, int]:
    """Start a writer, send `signum` once it has written FRAMES_BEFORE_SIGNAL frames; return
    (its exit code, the number of frames it reported written)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), str(REPO_ROOT / "tests")])}
    process = subprocess.Popen(
        [sys.executable, "-c", WRITER_SCRIPT, str(folder)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    reported = 0
    while reported < FRAMES_BEFORE_SIGNAL:
        line = process.stdout.readline()
        if not line:
            process.wait(timeout=10)
            pytest.fail(f"writer died early: {process.stderr.read()}")
        reported = int(line) + 1
    process.send_signal(signum)
    reported += len(process.stdout.read().split())
    process.wait(timeout=20)
    process.stderr.close()
    return process.returncode, reported


def test_sigkill_then_recovery_keeps_all_but_the_last_half_second(tmp_path):
    returncode, reported = run_writer_until_signal(tmp_path, signal.SIGKILL)
    assert returncode == -signal.SIGKILL
    assert [path.name for path in tmp_path.iterdir()] == ["episode.partial.mcap"]

    [result] = recover_folder(tmp_path)

    assert result.problem is None
    assert [path.name for path in tmp_path.iterdir()] == ["episode.mcap"]
    assert reported - MAX_LOST_FRAMES <= result.frames_recovered <= reported + 1
    assert verify_recording(result.recording_path).problems == ()
    with open_recording(result.recording_path) as recording:
        assert recording.metadata.recovered and recording.metadata.end_status is None
        last = len(recording) - 1
        assert recording.food_state(last) == ground_truth(last)["food_state"]


@pytest.mark.parametrize(
    ("signum", "returncode"),
    [(signal.SIGTERM, 128 + signal.SIGTERM), (signal.SIGINT, -signal.SIGINT)],
)
def test_stop_signals_close_the_file_cleanly(tmp_path, signum, returncode):
    actual_returncode, reported = run_writer_until_signal(tmp_path, signum)

    assert actual_returncode == returncode
    assert [path.name for path in tmp_path.iterdir()] == ["episode.mcap"]
    report = verify_recording(tmp_path / "episode.mcap")
    assert report.problems == ()
    assert reported <= report.frame_count <= reported + 1
    with open_recording(tmp_path / "episode.mcap") as recording:
        assert recording.metadata.end_status == contract.END_STATUS_INTERRUPTED
        assert recording.metadata.recorded_frame_count == len(recording)
