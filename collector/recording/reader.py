"""`open_recording`: random access and streaming over an avil recording, read-only.

    with open_recording("recordings/ep0001.mcap") as recording:
        rgb = recording.frame_rgb(10)  # HxWx3 uint8
        q_rad = recording.joints(10)  # (6,), contract.JOINT_NAMES order
        for frame in recording.iter_frames():
            ...
        recording.ground_truth_topics  # those of contract's ground-truth topics the file has

Opening reads only the summary and message indexes (`collector.recording.index`); a frame
read decompresses the one chunk that holds it (chunks are 64 KiB). Frames are numbered
0..len-1 in log-time order, each with the messages of every paired topic the file has: the
camera image and joint states, and the ground truth it was recorded with (none from a real
camera and arm). Any file that is not a readable recording raises one `RecordingError`
naming the file and the problem.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, TypeVar

import numpy as np
from google.protobuf.message import DecodeError
from mcap.exceptions import McapError

from collector.recording import codecs, contract, messages
from collector.recording.frame_ranges import ranges_of
from collector.recording.index import FrameIndex, build_frame_index, open_seeking_reader
from collector.recording.integrity import ChunkCheck, damaged_chunks
from collector.recording.metadata import RecordingMetadata, parse_metadata
from collector.recording.types import (
    BoxPx,
    CameraIntrinsics,
    FoodState,
    RecordingError,
    SpoonTipPose,
)

_Result = TypeVar("_Result")
_MCAP_READ_ERRORS = (McapError, struct.error, ValueError, OverflowError, EOFError)
"""What the mcap library raises on corrupt data (CRC mismatches are ValueErrors, lengths past
any buffer OverflowErrors)."""


@dataclass(frozen=True)
class RecordedFrame:
    """One camera frame and everything recorded with it.

    The ground-truth fields are None when the recording lacks their topic
    (`Recording.ground_truth_topics`); `bowl_box` is None too when the bowl was out of view.
    The fields after the timestamp are named by `codecs.FRAME_CODECS`.
    """

    index: int  # 0..len-1
    timestamp_ns: int  # log time: log_time_start_ns + simulation time of the frame
    jpeg: bytes
    joint_positions_rad: np.ndarray  # (6,), contract.JOINT_NAMES order
    bowl_box: BoxPx | None
    spoon_tip: SpoonTipPose | None  # T_world_tip
    food_state: FoodState | None

    def rgb(self) -> np.ndarray:
        """The decoded image, HxWx3 uint8 RGB."""
        return messages.decode_jpeg(self.jpeg)


class Recording:
    """An open recording; close it, or use it as a context manager.

    One open file with one read position: not for sharing between threads, nor across a
    fork (open one per DataLoader worker).
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._file = open(path, "rb")  # noqa: SIM115 - closed in close()
        try:
            self._reader, summary = open_seeking_reader(self._file, path)
            self.metadata: RecordingMetadata = parse_metadata(self._read_metadata(), path)
            self._index: FrameIndex = self._guard(
                lambda: build_frame_index(self._file, summary, path)
            )
            first_ns, start_ns = (
                int(self._index.frame_times_ns[0]),
                self.metadata.info.log_time_start_ns,
            )
            if first_ns < start_ns:
                raise RecordingError(
                    path, f"a frame at log time {first_ns} ns precedes log_time_start_ns {start_ns}"
                )
        except BaseException:
            self._file.close()
            raise
        self._cached_frame: RecordedFrame | None = None

    @property
    def scene_config(self) -> dict[str, Any]:
        """`SceneConfig.to_dict()` as the collector wrote it."""
        return self.metadata.info.scene_config

    @property
    def camera(self) -> CameraIntrinsics:
        return self.metadata.info.camera

    @property
    def camera_hz(self) -> float:
        return self.metadata.info.camera_hz

    @property
    def ground_truth_topics(self) -> tuple[str, ...]:
        """The ground-truth topics (of `codecs.GROUND_TRUTH_TOPICS`) every frame carries."""
        return tuple(codec.topic for codec in self._index.frame_codecs if not codec.required)

    @property
    def duration_s(self) -> float:
        """Frame count times the camera period."""
        return len(self) / self.camera_hz

    def message_counts(self) -> dict[str, int]:
        """Messages per topic, from the MCAP statistics record."""
        summary = self._index.summary
        counts = {} if summary.statistics is None else summary.statistics.channel_message_counts
        return {channel.topic: counts.get(channel.id, 0) for channel in summary.channels.values()}

    def frame_number(self, index: int) -> int:
        """The writer's frame index of frame `index`, from its exact log time: equal to
        `index` unless frames were lost (`metadata.recovery`)."""
        info = self.metadata.info
        return contract.frame_index_at(
            info.log_time_start_ns, self.timestamp_ns(index), info.camera_hz
        )

    def check_chunks(self) -> ChunkCheck:
        """Read every chunk and compare it with its CRC (`collector.recording.integrity`);
        the damaged frames are named by their writer's frame index (`frame_number`)."""
        summary = self._index.summary
        damaged = self._guard(lambda: damaged_chunks(self._file, summary.chunk_indexes))
        times_ns = self._index.frame_times_ns
        frame_numbers = (
            self.frame_number(int(position))
            for chunk in damaged
            for position in np.flatnonzero(
                (times_ns >= chunk.message_start_time_ns) & (times_ns <= chunk.message_end_time_ns)
            )
        )
        return ChunkCheck(self.path, len(summary.chunk_indexes), damaged, ranges_of(frame_numbers))

    def __len__(self) -> int:
        return int(self._index.frame_times_ns.size)

    def timestamp_ns(self, index: int) -> int:
        return int(self._index.frame_times_ns[self._checked(index)])

    def frame(self, index: int) -> RecordedFrame:
        """Frame `index` with everything recorded with it (the last one read is cached)."""
        index = self._checked(index)
        if self._cached_frame is None or self._cached_frame.index != index:
            log_time_ns = int(self._index.frame_times_ns[index])
            raw = self._guard(
                lambda: {
                    channel.topic: message.data
                    for _, channel, message in self._reader.iter_messages(
                        topics=self._frame_topics,
                        starting_at=log_time_ns,
                        ending_at=log_time_ns,
                    )
                }
            )
            self._cached_frame = self._decode_frame(index, log_time_ns, raw)
        return self._cached_frame

    def frame_jpeg(self, index: int) -> bytes:
        return self.frame(index).jpeg

    def frame_rgb(self, index: int) -> np.ndarray:
        return self.frame(index).rgb()

    def joints(self, index: int) -> np.ndarray:
        return self.frame(index).joint_positions_rad

    def bowl_box(self, index: int) -> BoxPx | None:
        """The bowl's box on frame `index`, None when out of view; a recording without the
        bowl-box topic raises RecordingError (its frames have no box to speak of)."""
        return self._ground_truth(index, codecs.BOWL_BOX).bowl_box

    def tip_pose(self, index: int) -> SpoonTipPose:
        """T_world_tip of frame `index`; RecordingError without the spoon-tip topic."""
        return self._ground_truth(index, codecs.SPOON_TIP).spoon_tip

    def food_state(self, index: int) -> FoodState:
        """The food counts of frame `index`; RecordingError without the food-state topic."""
        return self._ground_truth(index, codecs.FOOD_STATE).food_state

    def iter_frames(self) -> Iterator[RecordedFrame]:
        """Every frame in order, reading the file once from start to end."""
        index, group_time_ns, group = 0, 0, {}
        try:
            for _, channel, message in self._reader.iter_messages(
                topics=self._frame_topics, log_time_order=True
            ):
                if group and message.log_time != group_time_ns:
                    yield self._decode_frame(index, group_time_ns, group)
                    index, group = index + 1, {}
                group_time_ns = message.log_time
                group[channel.topic] = message.data
        except RecordingError:
            raise
        except _MCAP_READ_ERRORS as error:
            raise RecordingError(self.path, f"corrupt MCAP data: {error}") from error
        if group:
            yield self._decode_frame(index, group_time_ns, group)

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> Recording:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def _read_metadata(self) -> dict[str, dict[str, str]]:
        records = self._guard(lambda: list(self._reader.iter_metadata()))
        return {record.name: record.metadata for record in records}

    def _checked(self, index: int) -> int:
        if not -len(self) <= index < len(self):
            raise IndexError(f"frame {index} out of range for {len(self)} frames in {self.path}")
        return index % len(self)

    @property
    def _frame_topics(self) -> list[str]:
        return [codec.topic for codec in self._index.frame_codecs]

    def _ground_truth(self, index: int, codec: codecs.TopicCodec) -> RecordedFrame:
        """Frame `index`, which must carry `codec`'s topic."""
        if codec.topic not in self.ground_truth_topics:
            raise RecordingError(
                self.path, f"has no {codec.topic} topic (recorded without that ground truth)"
            )
        return self.frame(index)

    def _decode_frame(self, index: int, log_time_ns: int, raw: dict[str, bytes]) -> RecordedFrame:
        frame_codecs = self._index.frame_codecs
        missing = [codec.topic for codec in frame_codecs if codec.topic not in raw]
        if missing:
            raise RecordingError(self.path, f"frame {index} lacks {', '.join(missing)}")
        try:
            values = {codec.name: codec.parse(raw[codec.topic]) for codec in frame_codecs}
        except (DecodeError, ValueError) as error:
            raise RecordingError(self.path, f"frame {index} is malformed: {error}") from error
        return RecordedFrame(
            index=index,
            timestamp_ns=log_time_ns,
            **{codec.name: values.get(codec.name) for codec in codecs.FRAME_CODECS},
        )

    def _guard(self, read: Callable[[], _Result]) -> _Result:
        """Run a read of the MCAP file, turning the mcap library's errors into RecordingError."""
        try:
            return read()
        except RecordingError:
            raise
        except _MCAP_READ_ERRORS as error:
            raise RecordingError(self.path, f"corrupt MCAP data: {error}") from error


def open_recording(path: Path | str) -> Recording:
    """Open a recording for reading; a file that is not a readable recording is a
    RecordingError, a missing one a FileNotFoundError."""
    return Recording(Path(path))
