"""Turn `<name>.partial.mcap` files left by a crash into valid `<name>.mcap` recordings,
and damaged `<name>.mcap` files (truncated by a copy or a full disk) into sound ones.

A crashed writer leaves a file without a footer or summary: the official readers refuse it.
Its data section, though, holds every chunk finished before the crash, each with a CRC. The
recovery reads the records in order up to the first one that is cut off or fails its CRC,
keeps every frame that has all its paired messages (the required topics and the ground truth
the file has channels for), copies the messages and metadata
records byte for byte into a new file, and adds a `contract.METADATA_RECOVERY` record
(`recovered=true`). The new file is written as `<name>.recovering.tmp`, synced, renamed to
`<name>.mcap`, and only then is the partial file removed. A damaged finished recording is
never deleted: it is kept as `<name>.mcap.broken` beside the recovered `<name>.mcap`.
"""

from __future__ import annotations

import fcntl
import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import zstandard
from mcap.exceptions import McapError
from mcap.records import Channel, Header, McapRecord, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer as McapWriter

from collector.recording import codecs, contract
from collector.recording.durable_files import fsync_path
from collector.recording.metadata import parse_metadata, recovery_record
from collector.recording.reader import open_recording
from collector.recording.types import RecordingError
from collector.recording.writer import DEFAULT_COMPRESSION

_TRUNCATION_ERRORS = (
    McapError,
    ValueError,
    struct.error,
    EOFError,
    zstandard.ZstdError,
    RuntimeError,
)
"""What reading a cut-off record raises: mcap errors, CRC mismatches (ValueError), short
reads (struct.error), and the zstd and lz4 (RuntimeError) errors of a cut-off chunk."""


@dataclass(frozen=True)
class RecoveryResult:
    partial_path: Path
    recording_path: Path | None  # None when nothing was recovered
    frames_recovered: int
    problem: str | None  # why the partial file was left in place; None on success


_MCAP_MAGIC = b"\x89MCAP0\r\n"


def looks_recoverable(path: Path) -> bool:
    """Whether `path` may hold frames to recover: a partial file, or an MCAP file (by its
    magic bytes) that fails to open; junk of another kind never does."""
    if contract.is_partial(path):
        return True
    try:
        with open(path, "rb") as file:
            return file.read(len(_MCAP_MAGIC)) == _MCAP_MAGIC
    except OSError:
        return False


def recover_partial(partial: Path) -> RecoveryResult:
    """Recover one partial file; a file that cannot be recovered raises RecordingError and
    is left untouched."""
    if not contract.is_partial(partial):
        raise RecordingError(partial, f"not a partial recording (*{contract.PARTIAL_SUFFIX})")
    name = contract.episode_name(partial)
    target = contract.recording_path(partial.parent, name)
    if target.exists():
        raise RecordingError(partial, f"{target.name} exists already; left in place")
    frames = _recover_into(partial, name)
    partial.unlink()
    return RecoveryResult(partial, target, frames, None)


def recover_damaged(recording: Path) -> RecoveryResult:
    """Recover the readable frames of a damaged `<name>.mcap` into a new `<name>.mcap`,
    keeping the damaged file as `<name>.mcap.broken`; a file that cannot be recovered
    raises RecordingError and is left untouched."""
    if contract.is_partial(recording):
        return recover_partial(recording)
    try:
        open_recording(recording).close()
    except RecordingError:
        pass
    else:
        raise RecordingError(recording, "opens as it is: nothing to recover")
    name = contract.episode_name(recording)
    kept = recording.parent / f"{name}{contract.BROKEN_SUFFIX}"
    if kept.exists():
        raise RecordingError(recording, f"{kept.name} exists already; left in place")
    frames = _recover_into(recording, name, keep_as=kept)
    return RecoveryResult(recording, recording, frames, None)


def _recover_into(source_path: Path, name: str, keep_as: Path | None = None) -> int:
    """Copy the complete frames of `source_path` into `<name>.mcap` beside it, through a
    synced temporary file; with `keep_as`, first move the source there."""
    temp = source_path.parent / f"{name}{contract.RECOVERY_TEMP_SUFFIX}"
    target = contract.recording_path(source_path.parent, name)
    with open(source_path, "rb") as source:
        try:
            fcntl.flock(source.fileno(), fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError as error:
            raise RecordingError(
                source_path, "is still being written by a running writer"
            ) from error
        try:
            with open(temp, "wb") as output:
                frames = _copy_complete_frames(source, output, source_path)
                output.flush()
                os.fsync(output.fileno())
        except BaseException:
            temp.unlink(missing_ok=True)
            raise
    if keep_as is not None:
        source_path.rename(keep_as)
    os.replace(temp, target)
    fsync_path(source_path.parent)
    return frames


def recover_folder(folder: Path) -> list[RecoveryResult]:
    """Recover every partial file in `folder`; the ones that fail are reported, not raised."""
    results = []
    for partial in sorted(folder.glob(f"*{contract.PARTIAL_SUFFIX}")):
        try:
            results.append(recover_partial(partial))
        except (RecordingError, OSError) as error:
            results.append(RecoveryResult(partial, None, 0, str(error)))
    return results


def _copy_complete_frames(source: IO[bytes], output: IO[bytes], path: Path) -> int:
    reader = StreamReader(
        source, validate_crcs=True, record_size_limit=os.fstat(source.fileno()).st_size
    )
    records = reader.records
    header = _next_record(records)
    if not isinstance(header, Header):
        raise RecordingError(path, "not an MCAP file")
    writer = McapWriter(
        output, chunk_size=contract.CHUNK_SIZE_BYTES, compression=DEFAULT_COMPRESSION
    )
    writer.start(profile=header.profile, library=header.library)
    schema_ids: dict[int, int] = {}
    channels: dict[int, tuple[int, str]] = {}  # source id -> (output id, topic)
    metadata: dict[str, dict[str, str]] = {}
    frame_time_ns: int | None = None
    frame: list[Message] = []
    frames = 0
    while (record := _next_record(records)) is not None:
        if isinstance(record, Schema):
            schema_ids[record.id] = writer.register_schema(
                record.name, record.encoding, record.data
            )
        elif isinstance(record, Channel):
            channels[record.id] = (
                writer.register_channel(
                    record.topic,
                    record.message_encoding,
                    schema_ids.get(record.schema_id, 0),
                    record.metadata,
                ),
                record.topic,
            )
        elif isinstance(record, Metadata):
            metadata[record.name] = record.metadata
            writer.add_metadata(record.name, record.metadata)
        elif isinstance(record, Message) and record.channel_id in channels:
            if frame and record.log_time != frame_time_ns:
                frames += _write_if_complete(writer, channels, frame)
                frame = []
            frame_time_ns = record.log_time
            frame.append(record)
    frames += _write_if_complete(writer, channels, frame)
    parse_metadata(metadata, path)
    if frames == 0:
        raise RecordingError(path, "holds no complete frame to recover; left in place")
    writer.add_metadata(contract.METADATA_RECOVERY, recovery_record(path.name))
    writer.finish()
    return frames


def _next_record(records: Iterator[McapRecord]) -> McapRecord | None:
    """The next record, or None at the end of the file or at its first cut-off record."""
    try:
        return next(records, None)
    except _TRUNCATION_ERRORS:
        return None


def _write_if_complete(
    writer: McapWriter, channels: dict[int, tuple[int, str]], frame: list[Message]
) -> int:
    """Copy the messages of one log time if every paired topic of the file is among them
    (the writer registers all channels before the first frame); return 1 if so."""
    topics = {channels[message.channel_id][1] for message in frame}
    paired = codecs.frame_codecs(topic for _, topic in channels.values())
    if not all(codec.topic in topics for codec in paired):
        return 0
    for message in frame:
        writer.add_message(
            channels[message.channel_id][0],
            message.log_time,
            message.data,
            message.publish_time,
            message.sequence,
        )
    return 1
