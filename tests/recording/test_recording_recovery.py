"""Recovery of partial files cut at arbitrary points, in one process (no real crash)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from collector.recording import contract
from collector.recording.reader import open_recording
from collector.recording.recovery import recover_damaged, recover_folder, recover_partial
from collector.recording.types import RecordingError
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from tests.recording_helpers import gradient_rgb, ground_truth, write_episode, writer_config


@pytest.fixture(scope="module")
def partial_bytes(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """The bytes of a partial file after 60 frames, as a crash would leave them."""
    folder = tmp_path_factory.mktemp("live")
    with EpisodeWriter(writer_config(folder)) as writer:
        for index in range(60):
            writer.write_frame(index, rgb=gradient_rgb(index), **ground_truth(index))
        return writer.partial_path.read_bytes()


def test_recovery_keeps_every_complete_frame_wherever_the_file_was_cut(tmp_path, partial_bytes):
    recovered_counts = []
    for cut in range(1, 8):
        folder = tmp_path / f"cut{cut}"
        folder.mkdir()
        partial = folder / "episode.partial.mcap"
        partial.write_bytes(partial_bytes[: len(partial_bytes) * cut // 7])
        try:
            result = recover_partial(partial)
        except RecordingError as error:
            assert "no complete frame" in str(error) and cut == 1
            assert partial.exists()
            continue
        assert not partial.exists() and result.recording_path == folder / "episode.mcap"
        assert verify_recording(result.recording_path).problems == ()
        with open_recording(result.recording_path) as recording:
            assert recording.metadata.recovered
            assert len(recording) == result.frames_recovered
            last = len(recording) - 1
            assert (
                recording.joints(last).tolist()
                == ground_truth(last)["joint_positions_rad"].tolist()
            )
        recovered_counts.append(result.frames_recovered)
    assert recovered_counts == sorted(recovered_counts)
    assert 60 - 8 <= recovered_counts[-1] <= 60


def test_a_partial_still_being_written_is_left_alone(tmp_path):
    with EpisodeWriter(writer_config(tmp_path)) as writer:
        writer.write_frame(0, rgb=gradient_rgb(0), **ground_truth(0))
        before = writer.partial_path.read_bytes()
        [result] = recover_folder(tmp_path)
        assert result.recording_path is None and "still being written" in result.problem
        assert writer.partial_path.read_bytes() == before
        assert not (tmp_path / "episode.mcap").exists()
    assert verify_recording(tmp_path / "episode.mcap").ok


def test_a_partial_whose_recording_exists_is_left_alone(tmp_path, partial_bytes):
    write_episode(tmp_path, frame_indices=range(2))
    partial = contract.partial_path(tmp_path, "episode")
    partial.write_bytes(partial_bytes)
    with pytest.raises(RecordingError, match="exists already"):
        recover_partial(partial)
    assert partial.read_bytes() == partial_bytes


def test_a_partial_that_is_not_mcap_is_reported_and_kept(tmp_path, partial_bytes):
    (tmp_path / "junk.partial.mcap").write_bytes(b"not an mcap file at all" * 10)
    (tmp_path / "good.partial.mcap").write_bytes(partial_bytes)
    results = {result.partial_path.name: result for result in recover_folder(tmp_path)}
    assert results["good.partial.mcap"].problem is None
    assert "not an MCAP file" in results["junk.partial.mcap"].problem
    assert sorted(path.name for path in tmp_path.iterdir()) == ["good.mcap", "junk.partial.mcap"]


def test_recovery_refuses_a_finished_recording(tmp_path):
    path = write_episode(tmp_path, frame_indices=range(2))
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    with pytest.raises(RecordingError, match="not a partial recording"):
        recover_partial(path)
    assert hashlib.sha256(Path(path).read_bytes()).hexdigest() == digest


def test_a_partial_without_a_complete_frame_is_reported_and_kept(tmp_path):
    live = tmp_path / "live"
    with EpisodeWriter(writer_config(live)) as writer:
        header_and_metadata = writer.partial_path.read_bytes()
        writer.write_frame(0, rgb=gradient_rgb(0), **ground_truth(0))
    partial = contract.partial_path(tmp_path, "empty")
    partial.write_bytes(header_and_metadata)
    [result] = recover_folder(tmp_path)
    assert "no complete frame" in result.problem
    assert partial.read_bytes() == header_and_metadata
    assert not contract.recording_path(tmp_path, "empty").exists()
    assert not list(tmp_path.glob(f"*{contract.RECOVERY_TEMP_SUFFIX}"))


def test_a_damaged_recording_is_recovered_and_the_damaged_file_kept(tmp_path: Path) -> None:
    whole = write_episode(tmp_path, "copied", range(60)).read_bytes()
    damaged = tmp_path / "copied.mcap"
    damaged.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(RecordingError):
        open_recording(damaged)

    result = recover_damaged(damaged)

    assert result.recording_path == damaged
    assert verify_recording(damaged).ok
    with open_recording(damaged) as recording:
        assert 0 < len(recording) == result.frames_recovered < 60
        assert recording.metadata.recovered
    assert (tmp_path / "copied.mcap.broken").read_bytes() == whole[: len(whole) // 2]
    with pytest.raises(RecordingError, match="opens as it is: nothing to recover"):
        recover_damaged(damaged)
