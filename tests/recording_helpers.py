"""Synthetic episodes for the recording tests: frames and ground truth made up from the index,
and the layout of a written file that damage tests compare recovery with."""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Message, Metadata
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import MCAP0_MAGIC
from mcap.writer import Writer as McapWriter
from mcap_protobuf.schema import register_schema

from collector.recording import codecs, contract
from collector.recording import messages as recording_messages
from collector.recording.metadata import EpisodeInfo, start_records
from collector.recording.types import BoxPx, CameraIntrinsics, FoodState, Outcome, SpoonTipPose
from collector.recording.writer import EpisodeWriter, EpisodeWriterConfig
from collector.sim.scene_config import SceneConfig

CAMERA_HZ = 30.0
LOG_TIME_START_NS = 1_700_000_000_000_000_000
SCENE = SceneConfig(bowl="PS", food="liquid", position="P2", seed=7)


def camera(width_px: int = 320, height_px: int = 240) -> CameraIntrinsics:
    return CameraIntrinsics(width_px, height_px, 300.5, 301.5, width_px / 2 - 0.5, height_px / 2)


def gradient_rgb(index: int, width_px: int = 320, height_px: int = 240) -> np.ndarray:
    """A colour gradient that moves with the frame index."""
    y, x = np.mgrid[0:height_px, 0:width_px]
    return np.stack(
        [(x + 3 * index) % 256, (y + 5 * index) % 256, np.full_like(x, (7 * index) % 256)], -1
    ).astype(np.uint8)


def ground_truth(index: int) -> dict[str, Any]:
    """write_frame keyword arguments besides rgb, different at every index; no bowl box at
    every fifth frame."""
    return {
        "joint_positions_rad": np.linspace(-1.5, 1.5, 6) + 0.01 * index,
        "bowl_box": None if index % 5 == 4 else BoxPx(10.5 + index, 20.25, 110.0 + index, 140.75),
        "spoon_tip": SpoonTipPose((0.1 * index, -0.2, 0.35), (0.0, 0.6, 0.0, 0.8)),
        "food_state": FoodState(index % 50, 100 - index % 50, index // 3, 2),
    }


def frame_values(
    index: int, ground_truth_topics: tuple[str, ...] = codecs.GROUND_TRUTH_TOPICS
) -> dict[str, Any]:
    """`ground_truth(index)` with only the ground truth of `ground_truth_topics`: the
    write_frame keyword arguments besides rgb of a recording that declares them."""
    declared = {codecs.CODEC_BY_TOPIC[topic].name for topic in ground_truth_topics}
    return {
        name: value
        for name, value in ground_truth(index).items()
        if name == codecs.JOINT_STATES.name or name in declared
    }


def writer_config(folder: Path, name: str = "episode", **overrides: Any) -> EpisodeWriterConfig:
    values: dict[str, Any] = {
        "folder": folder,
        "name": name,
        "operator": "expert:test",
        "scene_config": SCENE.to_dict(),
        "camera": camera(),
        "camera_hz": CAMERA_HZ,
        "log_time_start_ns": LOG_TIME_START_NS,
    }
    values.update(overrides)
    return EpisodeWriterConfig(**values)


def write_episode(
    folder: Path,
    name: str = "episode",
    frame_indices: range | list[int] = range(12),
    outcome: Outcome | None = None,
    **overrides: Any,
) -> Path:
    """A closed recording of gradient frames; returns its path."""
    config = writer_config(folder, name, **overrides)
    with EpisodeWriter(config) as writer:
        for index in frame_indices:
            rgb = gradient_rgb(index, config.camera.width_px, config.camera.height_px)
            writer.write_frame(index, rgb=rgb, **frame_values(index, config.ground_truth_topics))
        return writer.close(outcome)


def write_raw_mcap(
    path: Path,
    frame_count: int,
    skip: frozenset[tuple[str, int]] = frozenset(),
    time_offsets_ns: dict[int, int] | None = None,
    metadata_overrides: dict[str, dict[str, str]] | None = None,
    extra_metadata: dict[str, dict[str, str]] | None = None,
    foreign_schema_topic: str | None = None,
    topics: tuple[str, ...] = tuple(codecs.CODEC_BY_TOPIC),
) -> Path:
    """An MCAP file written without EpisodeWriter, to break the contract on purpose: only
    `topics` get channels, `skip` leaves out (topic, frame) messages, `time_offsets_ns`
    shifts frames off the cadence, `metadata_overrides` replaces keys of the metadata
    records, `extra_metadata` adds records, `foreign_schema_topic` gets a ROS 2 schema instead
    of ours."""
    info = EpisodeInfo(
        operator="test",
        scene_config=SCENE.to_dict(),
        camera=camera(),
        camera_hz=CAMERA_HZ,
        control_hz=60.0,
        log_time_start_ns=LOG_TIME_START_NS,
        start_time_utc="2025-01-01T00:00:00.000+00:00",
        software_version="test",
    )
    with open(path, "wb") as stream:
        writer = McapWriter(stream, chunk_size=contract.CHUNK_SIZE_BYTES)
        writer.start()
        channels = {
            codec.topic: writer.register_channel(
                codec.topic, "protobuf", register_schema(writer, codec.message_class)
            )
            for codec in codecs.CODECS
            if codec.topic in topics and codec.topic != foreign_schema_topic
        }
        if foreign_schema_topic is not None:
            schema_id = writer.register_schema("sensor_msgs/msg/CompressedImage", "ros2msg", b"")
            channels[foreign_schema_topic] = writer.register_channel(
                foreign_schema_topic, "cdr", schema_id
            )
        for name, record in start_records(info).items():
            writer.add_metadata(name, {**record, **(metadata_overrides or {}).get(name, {})})
        for name, record in (extra_metadata or {}).items():
            writer.add_metadata(name, record)
        for index in range(frame_count):
            log_time_ns = contract.frame_log_time_ns(LOG_TIME_START_NS, index, CAMERA_HZ)
            log_time_ns += (time_offsets_ns or {}).get(index, 0)
            for topic, data in _frame_messages(index, log_time_ns).items():
                if topic in channels and (topic, index) not in skip:
                    writer.add_message(channels[topic], log_time_ns, data, log_time_ns)
        writer.finish()
    return path


def _frame_messages(index: int, log_time_ns: int) -> dict[str, bytes]:
    """Every topic's serialized message at frame `index`, a calibration included."""
    values = {
        **ground_truth(index),
        codecs.CAMERA_IMAGE.name: recording_messages.encode_jpeg(gradient_rgb(index), 90),
        codecs.CAMERA_CALIBRATION.name: camera(),
    }
    return {
        codec.topic: codec.serialize(values[codec.name], log_time_ns) for codec in codecs.CODECS
    }


@dataclass(frozen=True)
class ChunkLayout:
    """One chunk record of an undamaged file."""

    start: int  # offset of its opcode
    end: int  # offset past its last byte
    records_start: int  # offset of its records: the bytes its CRC covers, for no compression


@dataclass(frozen=True)
class RecordingLayout:
    """Where everything lies in an undamaged recording, found by walking its records and
    checked against the mcap library's own stream reader: the oracle that damage tests
    compare recovery with."""

    records: tuple[tuple[int, int, int], ...]  # (opcode, start, end) of every record
    chunks: tuple[ChunkLayout, ...]
    frame_chunks: dict[int, frozenset[int]]  # frame index -> the chunks its paired messages are in
    frame_messages: dict[int, dict[str, bytes]]  # frame index -> paired topic -> message data
    unprotected: tuple[tuple[int, int], ...]  # spans no CRC covers: the header and metadata
    metadata_spans: dict[str, tuple[int, int]]  # metadata record name -> (start, end)

    def frames_in(self, chunk_numbers: set[int]) -> set[int]:
        """The frames all of whose paired messages lie in those chunks."""
        return {index for index, where in self.frame_chunks.items() if where <= chunk_numbers}

    def chunks_within(self, end: int) -> set[int]:
        """The chunks that lie wholly before offset `end`."""
        return {number for number, chunk in enumerate(self.chunks) if chunk.end <= end}

    def chunks_touching(self, offsets: list[int]) -> set[int]:
        return {
            number
            for number, chunk in enumerate(self.chunks)
            if any(chunk.start <= offset < chunk.end for offset in offsets)
        }

    def crc_covered_chunks_touching(self, offsets: list[int]) -> set[int]:
        return {
            number
            for number, chunk in enumerate(self.chunks)
            if any(chunk.records_start <= offset < chunk.end for offset in offsets)
        }

    def touches_unprotected(self, offsets: list[int]) -> bool:
        return any(start <= offset < end for start, end in self.unprotected for offset in offsets)


def recording_layout(data: bytes, frame_count: int) -> RecordingLayout:
    """The layout of `data`, an undamaged recording (finished, or a crash's partial file) of
    frames 0..frame_count-1 written by `write_episode`'s writer settings."""
    walked = []
    offset = 8
    while offset + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, offset)
        walked.append((opcode, offset, offset + 9 + length))
        offset += 9 + length
        if opcode == Opcode.FOOTER:
            break
    reader_records = []
    try:
        reader_records.extend(StreamReader(io.BytesIO(data), emit_chunks=True).records)
    except EndOfFile:
        assert not data.endswith(MCAP0_MAGIC)  # only a partial file ends without a footer
    assert [type(record).__name__.upper() for record in reader_records] == [
        Opcode(opcode).name.replace("_", "") for opcode, _, _ in walked
    ]
    index_by_time = {
        contract.frame_log_time_ns(LOG_TIME_START_NS, index, CAMERA_HZ): index
        for index in range(frame_count)
    }
    chunks, topics, frame_chunks, frame_messages = [], {}, {}, {}
    for record, (_, start, end) in zip(reader_records, walked, strict=True):
        if not isinstance(record, Chunk):
            continue
        number = len(chunks)
        inner = breakup_chunk(record, validate_crc=True)
        topics.update({r.id: r.topic for r in inner if isinstance(r, Channel)})
        records_start = end - len(record.data)
        chunks.append(ChunkLayout(start, end, records_start))
        for message in (r for r in inner if isinstance(r, Message)):
            topic = topics[message.channel_id]
            if (
                topic in codecs.CODEC_BY_TOPIC
                and codecs.CODEC_BY_TOPIC[topic] in codecs.FRAME_CODECS
            ):
                index = index_by_time[message.log_time]
                frame_chunks[index] = frame_chunks.get(index, frozenset()) | {number}
                frame_messages.setdefault(index, {})[topic] = message.data
    paired = {codec.topic for codec in codecs.frame_codecs(topics.values())}
    complete = {index for index, messages in frame_messages.items() if messages.keys() == paired}
    unprotected = tuple(
        (start, end) for opcode, start, end in walked if opcode in (Opcode.HEADER, Opcode.METADATA)
    )
    metadata_spans = {
        record.name: (start, end)
        for record, (_, start, end) in zip(reader_records, walked, strict=True)
        if isinstance(record, Metadata)
    }
    return RecordingLayout(
        records=tuple(walked),
        chunks=tuple(chunks),
        frame_chunks={index: frame_chunks[index] for index in complete},
        frame_messages={index: frame_messages[index] for index in complete},
        unprotected=((0, 8), *unprotected),
        metadata_spans=metadata_spans,
    )


def flipped(data: bytes, flips: list[tuple[int, int]]) -> bytes:
    """`data` with the byte at each offset XORed with its (non-zero) mask."""
    damaged = bytearray(data)
    for offset, mask in flips:
        damaged[offset] ^= mask
    return bytes(damaged)


def without_chunks(data: bytes, layout: RecordingLayout, dropped: set[int]) -> bytes:
    """`data` with the chunk records numbered `dropped` cut out (their message indexes stay)."""
    kept, offset = [], 0
    for number in sorted(dropped):
        chunk = layout.chunks[number]
        kept.append(data[offset : chunk.start])
        offset = chunk.end
    return b"".join([*kept, data[offset:]])
