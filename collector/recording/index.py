"""The frame index of a recording, built from the MCAP summary without reading any chunk.

Opening a recording reads the summary (schemas, channels, chunk indexes) and, for every
chunk, only the message index records that follow it: (log time, offset) per message. From
those it checks that the file follows the contract (schemas, every required topic, one
message per frame on each paired topic it has: the required ones and the ground truth it
carries) and keeps the sorted frame log times, so a frame is found by bisection and read by
decompressing the one chunk that holds it.
"""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.exceptions import InvalidMagic, McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import MessageIndex
from mcap.summary import Summary
from mcap.well_known import MessageEncoding, SchemaEncoding

from collector.recording import codecs, contract
from collector.recording.integrity import read_footer, summary_crc_matches
from collector.recording.types import RecordingError

_MAX_LOG_TIME_NS = np.iinfo(np.int64).max  # frame times are kept as int64


@dataclass(frozen=True)
class FrameIndex:
    """Sorted log times (ns) of the frames, the paired topics, and the channel id of each
    contract topic the file has."""

    frame_times_ns: np.ndarray  # int64, strictly increasing, one per camera frame
    frame_codecs: tuple[codecs.TopicCodec, ...]  # the required paired topics and the ground truth
    channel_ids: dict[str, int]  # contract topic -> channel id
    summary: Summary


def open_seeking_reader(stream: IO[bytes], path: Path) -> tuple[SeekingReader, Summary]:
    """An MCAP reader and the file's summary; a file that is not a finished MCAP file is a
    RecordingError."""
    try:
        reader = SeekingReader(stream, validate_crcs=True)
    except InvalidMagic as error:
        raise RecordingError(path, "not an MCAP file (bad magic bytes)") from error
    except (McapError, struct.error) as error:
        raise RecordingError(path, "not an MCAP file (too short)") from error
    try:
        summary = reader.get_summary()
    except (McapError, struct.error, ValueError, OverflowError, OSError) as error:
        hint = " (run `avil-recordings recover`)" if contract.is_partial(path) else ""
        raise RecordingError(
            path, f"truncated or never closed: no valid MCAP footer or summary{hint}"
        ) from error
    if summary is None:
        raise RecordingError(path, "MCAP file has no summary section to index")
    footer = read_footer(stream)
    if footer is None or not summary_crc_matches(stream, footer):
        raise RecordingError(
            path, "damaged: the summary section fails its CRC (run `avil-recordings recover`)"
        )
    return reader, summary


def build_frame_index(stream: IO[bytes], summary: Summary, path: Path) -> FrameIndex:
    """Check the channels against the contract and collect the frame times."""
    channel_ids = _contract_channel_ids(summary, path)
    frame_codecs = codecs.frame_codecs(channel_ids)
    times_by_channel = _message_times_by_channel(stream, summary, set(channel_ids.values()), path)
    paired_times = {
        codec.topic: np.sort(
            np.array(times_by_channel.get(channel_ids[codec.topic], []), dtype=np.int64)
        )
        for codec in frame_codecs
    }
    frame_times_ns = paired_times[contract.TOPIC_CAMERA_IMAGE]
    if frame_times_ns.size == 0:
        raise RecordingError(path, "holds no camera frames")
    duplicates = frame_times_ns[1:][np.diff(frame_times_ns) == 0]
    if duplicates.size:
        raise RecordingError(path, f"two camera frames share the log time {duplicates[0]} ns")
    for topic, times in paired_times.items():
        if not np.array_equal(times, frame_times_ns):
            unmatched = np.setxor1d(times, frame_times_ns)
            first = int(unmatched[0]) if unmatched.size else int(times[0])
            raise RecordingError(
                path,
                f"unpaired topics: {topic} has {times.size} messages for {frame_times_ns.size} "
                f"camera frames (first mismatch at log time {first} ns)",
            )
    return FrameIndex(frame_times_ns, frame_codecs, channel_ids, summary)


def _contract_channel_ids(summary: Summary, path: Path) -> dict[str, int]:
    channel_ids: dict[str, int] = {}
    for channel in summary.channels.values():
        codec = codecs.CODEC_BY_TOPIC.get(channel.topic)
        if codec is None:
            continue
        expected = codec.schema_name
        schema = summary.schemas.get(channel.schema_id)
        actual = "no schema" if schema is None else f"{schema.encoding} schema {schema.name!r}"
        if (
            schema is None
            or schema.name != expected
            or schema.encoding != SchemaEncoding.Protobuf
            or channel.message_encoding != MessageEncoding.Protobuf
        ):
            raise RecordingError(
                path,
                f"foreign schema: {channel.topic} has {actual}, expected protobuf {expected!r}",
            )
        if channel.topic in channel_ids:
            raise RecordingError(path, f"topic {channel.topic} has more than one channel")
        channel_ids[channel.topic] = channel.id
    missing = [topic for topic in codecs.REQUIRED_TOPICS if topic not in channel_ids]
    if missing:
        raise RecordingError(path, f"lacks the required topics {', '.join(missing)}")
    return channel_ids


def _message_times_by_channel(
    stream: IO[bytes], summary: Summary, channel_ids: set[int], path: Path
) -> dict[int, list[int]]:
    times: dict[int, list[int]] = {channel_id: [] for channel_id in channel_ids}
    for chunk_index in summary.chunk_indexes:
        if not channel_ids & chunk_index.message_index_offsets.keys():
            continue
        stream.seek(chunk_index.chunk_start_offset + chunk_index.chunk_length)
        block = stream.read(chunk_index.message_index_length)
        if len(block) != chunk_index.message_index_length:
            raise RecordingError(path, "truncated: a message index lies past the end of the file")
        for index in _message_indexes(block, path):
            if index.channel_id in times:
                log_times = [log_time for log_time, _ in index.records]
                if log_times and max(log_times) > _MAX_LOG_TIME_NS:
                    raise RecordingError(path, "corrupt message index (a log time past 2^63 ns)")
                times[index.channel_id].extend(log_times)
    return times


def _message_indexes(block: bytes, path: Path) -> list[MessageIndex]:
    data = ReadDataStream(io.BytesIO(block))
    indexes = []
    try:
        while data.count < len(block):
            if data.read1() != Opcode.MESSAGE_INDEX:
                raise RecordingError(path, "corrupt message index")
            length = data.read8()
            start = data.count
            indexes.append(MessageIndex.read(data))
            if data.count - start != length:
                raise RecordingError(path, "corrupt message index")
    except (McapError, struct.error) as error:
        raise RecordingError(path, "corrupt message index") from error
    return indexes
