"""Turn `<name>.partial.mcap` files left by a crash into valid `<name>.mcap` recordings, and
damaged `<name>.mcap` files (a flipped bit, a cut-off copy, a full disk) into sound ones.

A crashed writer leaves a file without a footer or summary, which the official readers
refuse; a damaged file has chunks that are cut off or fail their CRC. Recovery scans the file
with `collector.recording.salvage`, which keeps every intact chunk, and copies into a new file
every frame that has all its paired messages (the required topics and the ground truth the
file has channels for), byte for byte at its exact log times, the calibration messages, the
metadata records, and a `contract.METADATA_RECOVERY` record naming the frames lost: by frame
index (`contract.frame_index_at`), the gaps between the frames kept and, when the file has the
writer's count, those after the last one. A recording whose every calibration message was lost
gets one made from its camera metadata at its first frame; one whose channel definitions were
lost with their chunk, and that has no summary repeating them, gets those its writer registers
for the ground truth its metadata declares (`contract.KEY_GROUND_TRUTH_TOPICS`).

Nothing is deleted or overwritten before the new file is complete: it is written as
`<name>.recovering.tmp`, synced, checked with `verify_recording`, and linked to `<name>.mcap`,
which must not exist yet (a damaged `<name>.mcap` is first linked to `<name>.mcap.broken`,
where it stays). A partial file is then removed when the scan found no damage but a cut-off
end, as a crash leaves it; one with other damage is kept as `<name>.mcap.broken`.
"""

from __future__ import annotations

import errno
import fcntl
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from mcap.records import Channel, Message, Schema
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import MCAP0_MAGIC
from mcap.writer import Writer as McapWriter
from mcap_protobuf.schema import build_file_descriptor_set

from collector.recording import codecs, contract
from collector.recording.durable_files import fsync_path
from collector.recording.frame_ranges import FrameRange, missing_ranges
from collector.recording.metadata import parse_metadata, recovery_record, software_version
from collector.recording.reader import open_recording
from collector.recording.salvage import Salvage, add_definition, salvage
from collector.recording.types import RecordingError
from collector.recording.verify import verify_recording
from collector.recording.writer import DEFAULT_COMPRESSION

_NO_HARD_LINKS = frozenset({errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP})
"""What `os.link` fails with on a file system without hard links."""


@dataclass(frozen=True)
class RecoveryResult:
    partial_path: Path  # the file recovered from: a partial file or a damaged recording
    recording_path: Path | None  # None when nothing was recovered
    frames_recovered: int
    problem: str | None  # why the file was left in place; None on success
    lost_frame_ranges: tuple[FrameRange, ...] = ()  # frames known lost, by frame index
    kept_as: Path | None = None  # where the damaged file was kept, if it was


@dataclass(frozen=True)
class _Copied:
    """What `_copy_salvaged` wrote."""

    frames: int
    lost_frame_ranges: tuple[FrameRange, ...]


def looks_recoverable(path: Path) -> bool:
    """Whether `path` may hold frames to recover: a partial file, or an MCAP file (by its
    magic bytes; `recover_damaged` finds out whether it is damaged); junk of another kind
    never does."""
    if contract.is_partial(path):
        return True
    try:
        with open(path, "rb") as file:
            return file.read(len(MCAP0_MAGIC)) == MCAP0_MAGIC
    except OSError:
        return False


def recover_partial(partial: Path) -> RecoveryResult:
    """Recover one partial file; a file that cannot be recovered raises RecordingError and
    is left untouched."""
    if not contract.is_partial(partial):
        raise RecordingError(partial, f"not a partial recording (*{contract.PARTIAL_SUFFIX})")
    name = contract.episode_name(partial)
    target = contract.recording_path(partial.parent, name)
    kept = partial.parent / f"{name}{contract.BROKEN_SUFFIX}"
    if target.exists():
        raise RecordingError(partial, f"{target.name} exists already; left in place")
    temp, scan, copied = _write_verified(partial, name)
    keep = not scan.only_cut_off
    try:
        if keep and kept.exists():
            raise RecordingError(partial, f"{kept.name} exists already; left in place")
        _link_new(temp, target, partial)
    finally:
        temp.unlink(missing_ok=True)
    fsync_path(partial.parent)
    if keep:
        _link_new(partial, kept, partial)
    partial.unlink(missing_ok=True)  # already moved where the file system has no hard links
    fsync_path(partial.parent)
    return RecoveryResult(
        partial, target, copied.frames, None, copied.lost_frame_ranges, kept if keep else None
    )


def recover_damaged(recording: Path) -> RecoveryResult:
    """Recover the intact frames of a damaged `<name>.mcap` into a new `<name>.mcap`,
    keeping the damaged file as `<name>.mcap.broken`; a file that cannot be recovered, or
    that opens and passes its chunk CRC check, raises RecordingError and is left untouched."""
    if contract.is_partial(recording):
        return recover_partial(recording)
    _refuse_if_sound(recording)
    name = contract.episode_name(recording)
    kept = recording.parent / f"{name}{contract.BROKEN_SUFFIX}"
    if kept.exists():
        raise RecordingError(recording, f"{kept.name} exists already; left in place")
    temp, _, copied = _write_verified(recording, name)
    try:
        _link_new(recording, kept, recording)
        os.replace(temp, recording)
    finally:
        temp.unlink(missing_ok=True)
    fsync_path(recording.parent)
    return RecoveryResult(recording, recording, copied.frames, None, copied.lost_frame_ranges, kept)


def recover_folder(folder: Path) -> list[RecoveryResult]:
    """Recover every partial file in `folder`; the ones that fail are reported, not raised."""
    results = []
    for partial in sorted(folder.glob(f"*{contract.PARTIAL_SUFFIX}")):
        try:
            results.append(recover_partial(partial))
        except (RecordingError, OSError) as error:
            results.append(RecoveryResult(partial, None, 0, str(error)))
    return results


def _refuse_if_sound(recording: Path) -> None:
    try:
        with open_recording(recording) as opened:
            check = opened.check_chunks()
    except RecordingError:
        return
    if check.ok:
        raise RecordingError(recording, "opens and every chunk's CRC matches: nothing to recover")


def _write_verified(source: Path, name: str) -> tuple[Path, Salvage, _Copied]:
    """Write the recovered frames of `source` to `<name>.recovering.tmp`, synced and
    verified; return its path. On any failure the temporary file is removed."""
    temp = source.parent / f"{name}{contract.RECOVERY_TEMP_SUFFIX}"
    try:
        with open(source, "rb") as locked:
            try:
                fcntl.flock(locked.fileno(), fcntl.LOCK_SH | fcntl.LOCK_NB)
            except BlockingIOError as error:
                raise RecordingError(
                    source, "is still being written by a running writer"
                ) from error
            scan = salvage(source)
            try:
                with open(temp, "wb") as output:
                    copied = _copy_salvaged(scan, output, source)
                    output.flush()
                    os.fsync(output.fileno())
            except OSError as error:
                raise RecordingError(
                    source, f"cannot write {temp.name}: {error.strerror}; left in place"
                ) from error
        report = verify_recording(temp)
        if not report.ok:
            raise RecordingError(
                source,
                f"the recovered file fails verification ({report.problems[0]}); left in place",
            )
    except BaseException:
        temp.unlink(missing_ok=True)
        raise
    return temp, scan, copied


def _link_new(existing: Path, new: Path, source: Path) -> None:
    """Give `existing` the further name `new`, which must not exist (never overwrites); on a
    file system without hard links (FAT, exFAT) move it there instead, once `new` is checked
    to be free."""
    try:
        os.link(existing, new)
    except FileExistsError as error:
        raise RecordingError(source, f"{new.name} exists already; left in place") from error
    except OSError as error:
        if error.errno not in _NO_HARD_LINKS:
            raise RecordingError(source, f"cannot name {new.name}: {error.strerror}") from error
        if new.exists():
            raise RecordingError(source, f"{new.name} exists already; left in place") from error
        existing.rename(new)


def _copy_salvaged(scan: Salvage, output: IO[bytes], path: Path) -> _Copied:
    metadata = parse_metadata(scan.metadata, path)
    info = metadata.info
    if not scan.chunk_messages:
        raise RecordingError(path, "holds no complete frame to recover; left in place")
    schemas, channels = _definitions(scan, info.ground_truth_topics)
    topics = _contract_topics(channels, path)
    writer = McapWriter(
        output, chunk_size=contract.CHUNK_SIZE_BYTES, compression=DEFAULT_COMPRESSION
    )
    header = scan.header
    if header is None:
        writer.start(library=f"avil {software_version()}")
    else:
        writer.start(profile=header.profile, library=header.library)
    output_ids = {}
    for channel_id, topic in topics.items():
        channel = channels[channel_id]
        schema = schemas.get(channel.schema_id)
        if schema is None:
            raise RecordingError(path, f"the schema of {topic} is lost; left in place")
        output_ids[channel_id] = writer.register_channel(
            topic,
            channel.message_encoding,
            writer.register_schema(schema.name, schema.encoding, schema.data),
            channel.metadata,
        )
    for name, record in scan.metadata.items():
        if name != contract.METADATA_RECOVERY:
            writer.add_metadata(name, record)

    paired = [codec.topic for codec in codecs.frame_codecs(topics.values())]
    calibration = codecs.CAMERA_CALIBRATION
    calibration_id = output_ids[next(i for i, t in topics.items() if t == calibration.topic)]
    kept: list[int] = []
    last_frame_ns = info.log_time_start_ns - 1
    calibrations = 0
    for log_time_ns, group in _groups_by_log_time(scan.chunk_messages, topics):
        calibrations += len(group.get(calibration.topic, []))
        complete = all(len(group.get(topic, [])) == 1 for topic in paired)
        for topic, messages in group.items():
            if topic == calibration.topic or (complete and log_time_ns > last_frame_ns):
                for message in messages:
                    _copy(writer, output_ids[message.channel_id], message)
        if not complete or log_time_ns <= last_frame_ns:
            continue
        if calibrations == 0:
            data = calibration.serialize(info.camera, log_time_ns)
            writer.add_message(calibration_id, log_time_ns, data, log_time_ns)
            calibrations = 1
        last_frame_ns = log_time_ns
        kept.append(contract.frame_index_at(info.log_time_start_ns, log_time_ns, info.camera_hz))
    if not kept:
        raise RecordingError(path, "holds no complete frame to recover; left in place")
    first = metadata.first_frame_number  # frames before it were trimmed off, not lost
    frame_count = max(kept[-1] + 1, first + (metadata.recorded_frame_count or 0))
    lost = missing_ranges(kept, frame_count, first)
    writer.add_metadata(contract.METADATA_RECOVERY, recovery_record(path.name, lost))
    writer.finish()
    return _Copied(len(kept), lost)


def _definitions(
    scan: Salvage, ground_truth_topics: tuple[str, ...] | None
) -> tuple[dict[int, Schema], dict[int, Channel]]:
    """The schemas and channels a CRC vouches for; for topics whose channel is lost with its
    chunk, those the writer registers for the ground truth the metadata declares
    (`codecs.recorded_codecs`: schema and channel id k for the k-th topic); then those met
    outside chunks without a CRC."""
    schemas, channels = dict(scan.schemas), dict(scan.channels)
    if ground_truth_topics is not None:
        for number, codec in enumerate(codecs.recorded_codecs(ground_truth_topics), start=1):
            channel = Channel(
                id=number,
                schema_id=number,
                topic=codec.topic,
                message_encoding=MessageEncoding.Protobuf,
                metadata={},
            )
            if not add_definition(channels, channel):
                continue
            schemas.setdefault(
                number,
                Schema(
                    id=number,
                    name=codec.schema_name,
                    encoding=SchemaEncoding.Protobuf,
                    data=build_file_descriptor_set(codec.message_class).SerializeToString(),
                ),
            )
    for channel in scan.unverified_channels.values():
        add_definition(channels, channel)
    for schema_id, schema in scan.unverified_schemas.items():
        schemas.setdefault(schema_id, schema)
    return schemas, channels


def _contract_topics(channels: dict[int, Channel], path: Path) -> dict[int, str]:
    """The contract topic of each channel id (other channels are not copied); every required
    topic must have its channel."""
    topics: dict[int, str] = {}
    for channel_id, channel in sorted(channels.items()):
        if channel.topic not in codecs.CODEC_BY_TOPIC:
            continue
        if channel.topic in topics.values():
            raise RecordingError(path, f"topic {channel.topic} has more than one channel")
        topics[channel_id] = channel.topic
    missing = [topic for topic in codecs.REQUIRED_TOPICS if topic not in topics.values()]
    if missing:
        raise RecordingError(
            path,
            f"the channels of {', '.join(missing)} are lost (the chunk that defines them is "
            "damaged, and neither a summary nor the metadata says what they were); left in place",
        )
    return topics


def _groups_by_log_time(
    chunk_messages: Iterable[list[Message]], topics: dict[int, str]
) -> Iterator[tuple[int, dict[str, list[Message]]]]:
    """Runs of consecutive messages on contract topics that share a log time, by topic: the
    writer writes each frame's messages together, so a run is one frame (or the part of it
    that a lost chunk left)."""
    group: dict[str, list[Message]] = {}
    group_time_ns = 0
    for messages in chunk_messages:
        for message in messages:
            topic = topics.get(message.channel_id)
            if topic is None:
                continue
            if group and message.log_time != group_time_ns:
                yield group_time_ns, group
                group = {}
            group_time_ns = message.log_time
            group.setdefault(topic, []).append(message)
    if group:
        yield group_time_ns, group


def _copy(writer: McapWriter, channel_id: int, message: Message) -> None:
    writer.add_message(
        channel_id, message.log_time, message.data, message.publish_time, message.sequence
    )
