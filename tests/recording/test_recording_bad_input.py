"""Files that are not readable recordings: one RecordingError naming the file and the
problem in one line, and the file on disk stays as it was."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import pytest
from mcap.writer import Writer as McapWriter

from collector.recording import contract
from collector.recording.reader import open_recording
from collector.recording.types import RecordingError
from tests.recording_helpers import write_episode, write_raw_mcap


def _not_mcap(folder: Path) -> Path:
    path = folder / "notes.mcap"
    path.write_text("these are my notes, not a recording\n" * 20)
    return path


def _empty(folder: Path) -> Path:
    path = folder / "empty.mcap"
    path.write_bytes(b"")
    return path


def _truncated(folder: Path) -> Path:
    whole = write_episode(folder, "whole", range(20)).read_bytes()
    path = folder / "truncated.mcap"
    path.write_bytes(whole[: len(whole) // 2])
    return path


def _partial(folder: Path) -> Path:
    path = _truncated(folder).rename(contract.partial_path(folder, "crashed"))
    return path


def _foreign_schema(folder: Path) -> Path:
    return write_raw_mcap(
        folder / "foreign.mcap", 3, foreign_schema_topic=contract.TOPIC_CAMERA_IMAGE
    )


def _not_avil(folder: Path) -> Path:
    path = folder / "other.mcap"
    with open(path, "wb") as stream:
        writer = McapWriter(stream)
        writer.start()
        schema_id = writer.register_schema("Temperature", "jsonschema", b'{"type": "object"}')
        channel_id = writer.register_channel("/temperature", "json", schema_id)
        writer.add_message(channel_id, log_time=1, data=b'{"celsius": 21}', publish_time=1)
        writer.finish()
    return path


def _no_frames(folder: Path) -> Path:
    return write_episode(folder, "no_frames", range(0))


def _unpaired(folder: Path) -> Path:
    return write_raw_mcap(
        folder / "unpaired.mcap", 5, skip=frozenset({(contract.TOPIC_JOINT_STATES, 2)})
    )


def _version(version: str) -> Callable[[Path], Path]:
    def make(folder: Path) -> Path:
        overrides = {contract.METADATA_RECORDING: {contract.KEY_FORMAT_VERSION: version}}
        return write_raw_mcap(folder / f"version_{version}.mcap", 3, metadata_overrides=overrides)

    return make


BAD_FILES = {
    "not MCAP": (_not_mcap, "not an MCAP file"),
    "empty": (_empty, "not an MCAP file"),
    "truncated": (_truncated, "truncated or never closed"),
    "partial": (_partial, "avil-recordings recover"),
    "foreign schema": (
        _foreign_schema,
        f"foreign schema: {contract.TOPIC_CAMERA_IMAGE} has ros2msg schema",
    ),
    "not avil": (_not_avil, "not an avil recording"),
    "no frames": (_no_frames, "holds no camera frames"),
    "unpaired topics": (
        _unpaired,
        f"unpaired topics: {contract.TOPIC_JOINT_STATES} has 4 messages for 5",
    ),
    "newer version": (_version("2"), "format version 2 is newer than this avil reads"),
    "unknown version": (_version("0"), "format version 0 is unknown"),
    "malformed version": (_version("one"), "format_version = 'one' is malformed"),
}


@pytest.mark.parametrize("case", BAD_FILES)
def test_a_bad_file_gets_one_clear_error_and_stays_untouched(tmp_path, case):
    make, expected = BAD_FILES[case]
    path = make(tmp_path)
    digest, mtime_ns = hashlib.sha256(path.read_bytes()).hexdigest(), path.stat().st_mtime_ns

    with pytest.raises(RecordingError) as error_info:
        open_recording(path)

    message = str(error_info.value)
    assert isinstance(error_info.value, ValueError)
    assert message.startswith(f"{path}: ") and "\n" not in message
    assert expected in message
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest
    assert path.stat().st_mtime_ns == mtime_ns


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        open_recording(tmp_path / "nowhere.mcap")


def test_a_corrupt_chunk_is_a_recording_error_when_read(tmp_path):
    path = write_episode(tmp_path, frame_indices=range(20))
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    path.write_bytes(bytes(data))
    with (
        open_recording(path) as recording,
        pytest.raises(RecordingError, match="corrupt MCAP data"),
    ):
        for index in range(len(recording)):
            recording.frame(index)
    with (
        open_recording(path) as recording,
        pytest.raises(RecordingError, match="crc validation failed"),
    ):
        list(recording.iter_frames())
