"""Recovery of partial files cut at arbitrary points and of damaged recordings, in one process
(no real crash): what is kept, what is named lost, and what is left alone."""

from __future__ import annotations

import errno
import hashlib
import os
from pathlib import Path

import numpy as np
import pytest

from collector.recording import codecs, contract
from collector.recording.frame_ranges import FrameRange
from collector.recording.reader import open_recording
from collector.recording.recovery import recover_damaged, recover_folder, recover_partial
from collector.recording.trim import trim_recording
from collector.recording.types import RecordingError
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from tests.recording_helpers import (
    flipped,
    frame_values,
    gradient_rgb,
    ground_truth,
    recording_layout,
    write_episode,
    write_raw_mcap,
    writer_config,
)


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
    with pytest.raises(RecordingError, match="every chunk's CRC matches: nothing to recover"):
        recover_damaged(damaged)


@pytest.fixture(scope="module")
def long_episode(tmp_path_factory: pytest.TempPathFactory) -> tuple[bytes, bytes]:
    """The partial file of a 90-frame episode copied while the writer ran, and the finished
    recording."""
    folder = tmp_path_factory.mktemp("long")
    with EpisodeWriter(writer_config(folder)) as writer:
        for index in range(90):
            writer.write_frame(index, rgb=gradient_rgb(index), **ground_truth(index))
        partial = writer.partial_path.read_bytes()
        return partial, writer.close().read_bytes()


def test_every_chunk_after_a_damaged_one_is_recovered_and_the_lost_frames_named(
    tmp_path: Path, long_episode: tuple[bytes, bytes]
) -> None:
    partial_bytes = long_episode[0]
    layout = recording_layout(partial_bytes, 90)
    middle = layout.chunks[len(layout.chunks) // 2]
    damaged = flipped(
        partial_bytes, [(offset, 0x5A) for offset in range(middle.start, middle.start + 100)]
    )
    partial = contract.partial_path(tmp_path, "episode")
    partial.write_bytes(damaged)

    result = recover_partial(partial)

    intact = set(range(len(layout.chunks))) - {len(layout.chunks) // 2}
    kept = layout.frames_in(intact)
    lost = set(layout.frame_chunks) - kept
    assert len(kept) == result.frames_recovered and len(lost) == 7
    assert result.lost_frame_ranges == (FrameRange(min(lost), max(lost)),)
    assert verify_recording(result.recording_path).problems == ()
    with open_recording(result.recording_path) as recording:
        assert [recording.frame_number(i) for i in range(len(recording))] == sorted(kept)
        recovery = recording.metadata.recovery
        assert recovery.lost_frame_ranges == result.lost_frame_ranges
        assert recovery.describe() == f"recovered, 7 frames lost ({min(lost)}-{max(lost)})"
        assert recovery.source_file == partial.name
    assert not partial.exists() and result.kept_as == tmp_path / "episode.mcap.broken"
    assert result.kept_as.read_bytes() == damaged
    assert not list(tmp_path.glob(f"*{contract.RECOVERY_TEMP_SUFFIX}"))


def test_a_recovered_recording_counts_its_lost_frames_against_the_writers_count(
    tmp_path: Path, long_episode: tuple[bytes, bytes]
) -> None:
    finished = long_episode[1]
    layout = recording_layout(finished, 90)
    path = tmp_path / "episode.mcap"
    path.write_bytes(flipped(finished, [(layout.chunks[3].end - 10, 1)]))
    assert "CRC mismatch" in verify_recording(path).problems[0]

    result = recover_damaged(path)

    assert verify_recording(path).problems == ()
    with open_recording(path) as recording:
        metadata = recording.metadata
        assert metadata.recorded_frame_count == 90 == len(recording) + metadata.recovery.frames_lost
        assert metadata.end_status == contract.END_STATUS_COMPLETED
        assert result.lost_frame_ranges == metadata.recovery.lost_frame_ranges
    frames_of_chunk_3 = set(layout.frame_chunks) - layout.frames_in(
        set(range(len(layout.chunks))) - {3}
    )
    assert {n for r in result.lost_frame_ranges for n in range(r.first, r.last + 1)} == (
        frames_of_chunk_3
    )


def test_a_damaged_trimmed_recording_names_as_lost_only_frames_it_held(
    tmp_path: Path, long_episode: tuple[bytes, bytes]
) -> None:
    path = tmp_path / "episode.mcap"
    path.write_bytes(long_episode[1])
    trim_recording(path, 20, 79)
    trimmed = path.read_bytes()
    layout = recording_layout(trimmed, 90)
    assert len(layout.chunks) >= 3
    with open_recording(path) as recording:
        assert recording.metadata.first_frame_number == 20 == recording.frame_number(0)
    middle = len(layout.chunks) // 2
    path.write_bytes(flipped(trimmed, [(layout.chunks[middle].end - 10, 1)]))

    result = recover_damaged(path)

    lost = {n for r in result.lost_frame_ranges for n in range(r.first, r.last + 1)}
    intact = layout.frames_in(set(range(len(layout.chunks))) - {middle})
    assert lost == set(layout.frame_chunks) - intact and lost and min(lost) > 20
    assert verify_recording(path).problems == ()
    with open_recording(path) as recording:
        metadata = recording.metadata
        assert metadata.recorded_frame_count == 60 == len(recording) + metadata.recovery.frames_lost


def test_the_tail_after_the_last_frame_kept_counts_as_lost_when_the_writer_counted_it(
    tmp_path: Path, long_episode: tuple[bytes, bytes]
) -> None:
    finished = long_episode[1]
    layout = recording_layout(finished, 90)
    path = tmp_path / "episode.mcap"
    path.write_bytes(finished[: layout.chunks[-1].start + 50])  # the outcome record comes first

    result = recover_damaged(path)

    last_kept = max(layout.frames_in(set(range(len(layout.chunks) - 1))))
    assert result.lost_frame_ranges == (FrameRange(last_kept + 1, 89),)
    assert verify_recording(path).problems == ()


def test_a_recovery_that_would_not_verify_leaves_the_file_alone(tmp_path: Path) -> None:
    overrides = {contract.METADATA_CAMERA: {contract.KEY_FX_PX: "500.0"}}
    whole = write_raw_mcap(tmp_path / "raw.mcap", 6, metadata_overrides=overrides).read_bytes()
    (tmp_path / "raw.mcap").unlink()
    partial = contract.partial_path(tmp_path, "episode")
    partial.write_bytes(whole[: len(whole) - 200])

    with pytest.raises(RecordingError, match=r"fails verification \(.*calibration differs"):
        recover_partial(partial)

    assert [path.name for path in tmp_path.iterdir()] == [partial.name]
    assert partial.read_bytes() == whole[: len(whole) - 200]


def test_a_damaged_partial_whose_broken_copy_exists_is_left_alone(
    tmp_path: Path, long_episode: tuple[bytes, bytes]
) -> None:
    partial_bytes = long_episode[0]
    layout = recording_layout(partial_bytes, 90)
    damaged = flipped(partial_bytes, [(layout.chunks[2].end - 1, 1)])
    partial = contract.partial_path(tmp_path, "episode")
    partial.write_bytes(damaged)
    (tmp_path / "episode.mcap.broken").write_bytes(b"an earlier one")

    with pytest.raises(RecordingError, match=r"episode\.mcap\.broken exists already"):
        recover_partial(partial)

    assert sorted(path.name for path in tmp_path.iterdir()) == [
        "episode.mcap.broken",
        "episode.partial.mcap",
    ]
    assert partial.read_bytes() == damaged


def test_a_file_recovered_by_an_earlier_avil_still_verifies(tmp_path: Path) -> None:
    record = {
        contract.KEY_RECOVERED: "true",
        contract.KEY_SOURCE_FILE: "old.partial.mcap",
        contract.KEY_RECOVERED_AT_UTC: "2025-01-01T00:00:00.000+00:00",
    }
    path = write_raw_mcap(
        tmp_path / "old.mcap", 6, extra_metadata={contract.METADATA_RECOVERY: record}
    )
    assert verify_recording(path).problems == ()
    with open_recording(path) as recording:
        assert recording.metadata.recovery.frames_lost is None
        assert recording.metadata.recovery.describe() == "recovered"


def six_frames_recovered_with(path: Path, frames_lost: str, lost_ranges: str) -> Path:
    """A six-frame recording whose recovery record says `frames_lost` in `lost_ranges`."""
    record = {
        contract.KEY_RECOVERED: "true",
        contract.KEY_SOURCE_FILE: "x.partial.mcap",
        contract.KEY_RECOVERED_AT_UTC: "2025-01-01T00:00:00.000+00:00",
        contract.KEY_FRAMES_LOST: frames_lost,
        contract.KEY_LOST_FRAME_RANGES: lost_ranges,
    }
    return write_raw_mcap(path, 6, extra_metadata={contract.METADATA_RECOVERY: record})


def test_lost_frames_that_disagree_with_their_count_are_malformed(tmp_path: Path) -> None:
    path = six_frames_recovered_with(tmp_path / "x.mcap", "3", "2-3")
    with pytest.raises(RecordingError, match="frames_lost = 3 does not count the frames"):
        open_recording(path)


def test_frames_named_lost_must_be_missing_from_the_file(tmp_path: Path) -> None:
    path = six_frames_recovered_with(tmp_path / "x.mcap", "2", "2-3")
    [problem] = verify_recording(path).problems
    assert problem.startswith("broken cadence: frame 2 is at 66.667 ms, expected 133.333 ms")


@pytest.mark.parametrize("ground_truth_topics", [codecs.GROUND_TRUTH_TOPICS, ()])
def test_a_partial_whose_first_chunk_is_damaged_gets_its_writers_channels_back(
    tmp_path: Path, ground_truth_topics: tuple[str, ...]
) -> None:
    """The first chunk holds the schema and channel records, and a partial file has no
    summary repeating them: the ground truth its metadata declares says what they were."""
    config = writer_config(tmp_path / "live", ground_truth_topics=ground_truth_topics)
    with EpisodeWriter(config) as writer:
        for index in range(30):
            values = frame_values(index, ground_truth_topics)
            writer.write_frame(index, rgb=gradient_rgb(index), **values)
        written = writer.partial_path.read_bytes()
    layout = recording_layout(written, 30)
    partial = contract.partial_path(tmp_path, "episode")
    partial.write_bytes(flipped(written, [(layout.chunks[0].end - 1, 1)]))

    result = recover_partial(partial)

    assert result.lost_frame_ranges == (FrameRange(0, 6),)
    assert verify_recording(result.recording_path).problems == ()
    with open_recording(result.recording_path) as recording:
        assert recording.ground_truth_topics == ground_truth_topics
        assert recording.frame_number(0) == 7
        np.testing.assert_array_equal(recording.joints(0), ground_truth(7)["joint_positions_rad"])


def test_a_damaged_first_chunk_of_an_older_recording_is_rebuilt_from_its_summary(
    tmp_path: Path,
) -> None:
    """A file written before the ground truth was declared in its metadata (and with zstd
    chunks): the summary, which its footer's CRC vouches for, repeats the definitions."""
    written = write_raw_mcap(tmp_path / "raw.mcap", 30).read_bytes()
    layout = recording_layout(written, 30)
    path = tmp_path / "raw.mcap"
    path.write_bytes(flipped(written, [(layout.chunks[0].end - 1, 1)]))
    with open_recording(path) as recording:
        assert recording.metadata.info.ground_truth_topics is None
        assert not recording.check_chunks().ok

    result = recover_damaged(path)

    assert result.frames_recovered == 30 - len(result.lost_frame_ranges[0])
    assert result.lost_frame_ranges[0].first == 0
    assert verify_recording(path).problems == ()


def test_ground_truth_declared_but_not_recorded_fails_verify(tmp_path: Path) -> None:
    overrides = {contract.METADATA_RECORDING: {contract.KEY_GROUND_TRUTH_TOPICS: ""}}
    path = write_raw_mcap(tmp_path / "declared.mcap", 3, metadata_overrides=overrides)
    [problem] = verify_recording(path).problems
    assert problem == (
        "the metadata declares the ground truth none, the file has "
        f"{', '.join(codecs.GROUND_TRUTH_TOPICS)}"
    )


def test_recovery_moves_instead_of_linking_where_there_are_no_hard_links(
    tmp_path: Path, long_episode: tuple[bytes, bytes], monkeypatch: pytest.MonkeyPatch
) -> None:
    """As on FAT and exFAT, where `os.link` fails with EPERM: the files are moved, once the
    new names are checked to be free."""

    def no_hard_links(source: object, target: object) -> None:
        raise OSError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "link", no_hard_links)
    partial_bytes, finished = long_episode
    layout = recording_layout(partial_bytes, 90)
    partial = contract.partial_path(tmp_path, "crashed")
    partial.write_bytes(flipped(partial_bytes, [(layout.chunks[2].end - 1, 1)]))
    copied = tmp_path / "copied.mcap"
    copied.write_bytes(flipped(finished, [(layout.chunks[2].end - 1, 1)]))

    from_partial, from_copy = recover_partial(partial), recover_damaged(copied)

    assert sorted(path.name for path in tmp_path.iterdir()) == [
        "copied.mcap", "copied.mcap.broken", "crashed.mcap", "crashed.mcap.broken"
    ]  # fmt: skip
    assert from_partial.kept_as.read_bytes() == flipped(
        partial_bytes, [(layout.chunks[2].end - 1, 1)]
    )
    assert verify_recording(from_partial.recording_path).ok
    assert verify_recording(from_copy.recording_path).ok
