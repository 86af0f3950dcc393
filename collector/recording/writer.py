"""`EpisodeWriter`: writes one episode to one MCAP file, crash-safely.

The file is `<name>.partial.mcap` while it is written and becomes `<name>.mcap` only when it
is closed cleanly (`close`, or leaving the `with` block, also through an exception; with
`collector.recording.stop_signals.handle_stop_signals()` installed, Ctrl-C and SIGTERM wait for the
frame being written and then leave the block that way). A kill -9 leaves the partial file, which
`collector.recording.recovery` turns into a recording of every complete chunk. Chunks are at most
`contract.CHUNK_SIZE_BYTES` and at most `max_chunk_duration_s` of frames, and each finished
chunk is handed to the OS at once, so a crash loses at most that much.

While a partial file is written the writer holds an exclusive `flock` on it, so recovery
never touches a file that is still being written.
"""

from __future__ import annotations

import fcntl
import math
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from mcap.well_known import MessageEncoding
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_protobuf.schema import register_schema

from collector.recording import codecs, contract
from collector.recording import messages as recording_messages
from collector.recording.durable_files import fsync_path
from collector.recording.metadata import (
    EpisodeInfo,
    outcome_record,
    software_version,
    start_records,
    utc_now_iso,
)
from collector.recording.stop_signals import atomic_against_stop_signals
from collector.recording.types import BoxPx, CameraIntrinsics, FoodState, Outcome, SpoonTipPose

DEFAULT_COMPRESSION = CompressionType.NONE
"""JPEG payloads barely compress; uncompressed chunks write and read fastest."""


@dataclass(frozen=True)
class EpisodeWriterConfig:
    """Where an episode goes and what it is; the caller fills in the episode facts."""

    folder: Path  # the recordings folder
    name: str  # the episode name: the file becomes <folder>/<name>.mcap
    operator: str  # a person's name, or "expert:<name>" for a scripted expert
    scene_config: dict[str, Any]  # SceneConfig.to_dict()
    camera: CameraIntrinsics
    camera_hz: float = contract.DEFAULT_CAMERA_HZ  # camera frames per simulated second
    control_hz: float = contract.DEFAULT_CONTROL_HZ  # joint-target updates per simulated second
    jpeg_quality: int = 90  # 0-100, OpenCV's scale
    calibration_period_s: float = 1.0  # the calibration is repeated this often (sim time)
    max_chunk_duration_s: float = 0.25  # a chunk is closed after this much sim time at most
    compression: CompressionType = DEFAULT_COMPRESSION
    # The ground truth every frame carries (codecs.GROUND_TRUTH_TOPICS, or some of them; none
    # for a real camera and arm): only these get channels.
    ground_truth_topics: tuple[str, ...] = codecs.GROUND_TRUTH_TOPICS
    # Log time of frame 0; frame k is this plus its simulation time. The default, the wall
    # clock when the config is made, lets Foxglove show the date; pass 0 for reproducible files.
    log_time_start_ns: int = field(default_factory=time.time_ns)


class EpisodeWriter:
    """Writes the frames of one episode; use it as a context manager.

    Each `write_frame` writes one message on the camera image and joint states topics and on
    each of `config.ground_truth_topics`, all at the log time
    `contract.frame_log_time_ns(log_time_start_ns, frame_index, camera_hz)`.
    """

    def __init__(self, config: EpisodeWriterConfig) -> None:
        if config.camera_hz <= 0 or config.control_hz <= 0:
            raise ValueError("camera_hz and control_hz must be > 0")
        if not 0 <= config.jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be within 0-100, got {config.jpeg_quality}")
        self._frame_codecs = _declared_frame_codecs(config.ground_truth_topics)
        self._ground_truth_names = {
            codec.name for codec in self._frame_codecs if not codec.required
        }
        self.config = config
        self.partial_path = contract.partial_path(config.folder, config.name)
        self.final_path = contract.recording_path(config.folder, config.name)
        if self.final_path.exists():
            raise FileExistsError(f"{self.final_path}: a recording of that name exists")
        config.folder.mkdir(parents=True, exist_ok=True)
        self._file = open(self.partial_path, "xb")  # noqa: SIM115 - closed in close()
        fcntl.flock(self._file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        self._mcap = McapWriter(
            self._file, chunk_size=contract.CHUNK_SIZE_BYTES, compression=config.compression
        )
        self._mcap.start(library=f"avil {software_version()}")
        self._channel_ids = {
            codec.topic: self._mcap.register_channel(
                topic=codec.topic,
                message_encoding=MessageEncoding.Protobuf,
                schema_id=register_schema(self._mcap, codec.message_class),
            )
            for codec in codecs.recorded_codecs(config.ground_truth_topics)
        }
        info = EpisodeInfo(
            operator=config.operator,
            scene_config=config.scene_config,
            camera=config.camera,
            camera_hz=config.camera_hz,
            control_hz=config.control_hz,
            log_time_start_ns=config.log_time_start_ns,
            start_time_utc=utc_now_iso(),
            software_version=software_version(),
            ground_truth_topics=tuple(c.topic for c in self._frame_codecs if not c.required),
        )
        for name, record in start_records(info).items():
            self._mcap.add_metadata(name, record)
        self._frames_per_chunk = max(1, math.floor(config.max_chunk_duration_s * config.camera_hz))
        self._calibration_period_ns = round(config.calibration_period_s * 1e9)
        self._last_calibration_ns: int | None = None
        self._last_frame_index: int | None = None
        self._frames_in_chunk = 0
        self.frame_count = 0
        self._closed = False
        self._file.flush()

    def write_frame(
        self,
        frame_index: int,
        *,
        rgb: np.ndarray,
        joint_positions_rad: np.ndarray,
        **ground_truth: BoxPx | SpoonTipPose | FoodState | None,
    ) -> int:
        """Write camera frame `frame_index` and its paired messages; return its log time (ns).

        `rgb` is HxWx3 uint8 at the camera's size; `joint_positions_rad` follows
        `contract.JOINT_NAMES`. `ground_truth` holds one keyword for each of the recording's
        `ground_truth_topics`, and no other: `bowl_box` (a BoxPx, or None when the bowl is not
        in view), `spoon_tip` (a SpoonTipPose), `food_state` (a FoodState).
        Indices must increase strictly; a skipped index is written, but it breaks the exact
        cadence that `collector.recording.verify` checks.
        """
        if self._closed:
            raise ValueError(f"{self.partial_path}: the writer is closed")
        if self._last_frame_index is not None and frame_index <= self._last_frame_index:
            raise ValueError(
                f"frame_index {frame_index} does not follow {self._last_frame_index}: "
                "frame indices must increase strictly"
            )
        if frame_index < 0:
            raise ValueError(f"frame_index must be >= 0, got {frame_index}")
        camera = self.config.camera
        if rgb.shape != (camera.height_px, camera.width_px, 3) or rgb.dtype != np.uint8:
            raise ValueError(
                f"expected a {camera.height_px}x{camera.width_px}x3 uint8 image, "
                f"got {rgb.shape} {rgb.dtype}"
            )
        self._check_ground_truth_names(ground_truth.keys())
        values = {
            codecs.CAMERA_IMAGE.name: recording_messages.encode_jpeg(rgb, self.config.jpeg_quality),
            codecs.JOINT_STATES.name: np.asarray(joint_positions_rad, dtype=np.float64),
            **ground_truth,
        }
        log_time_ns = contract.frame_log_time_ns(
            self.config.log_time_start_ns, frame_index, self.config.camera_hz
        )
        serialized = [
            (codec.topic, _serialized(codec, values[codec.name], log_time_ns))
            for codec in self._frame_codecs
        ]
        if (
            self._last_calibration_ns is None
            or log_time_ns - self._last_calibration_ns >= self._calibration_period_ns
        ):
            calibration = codecs.CAMERA_CALIBRATION
            serialized.append((calibration.topic, calibration.serialize(camera, log_time_ns)))
            self._last_calibration_ns = log_time_ns
        with atomic_against_stop_signals():
            for topic, data in serialized:
                self._mcap.add_message(
                    channel_id=self._channel_ids[topic],
                    log_time=log_time_ns,
                    publish_time=log_time_ns,
                    data=data,
                    sequence=frame_index,
                )
            self._last_frame_index = frame_index
            self.frame_count += 1
            self._frames_in_chunk += 1
            if self._frames_in_chunk >= self._frames_per_chunk:
                self._mcap.flush()
                self._frames_in_chunk = 0
            else:
                self._file.flush()
        return log_time_ns

    def _check_ground_truth_names(self, names: Iterable[str]) -> None:
        given = set(names)
        undeclared = sorted(given - self._ground_truth_names)
        if undeclared:
            declared = ", ".join(sorted(self._ground_truth_names)) or "none"
            raise ValueError(
                f"{self.partial_path}: write_frame got {', '.join(undeclared)}, which the "
                f"recording does not declare (its ground truth: {declared})"
            )
        missing = sorted(self._ground_truth_names - given)
        if missing:
            raise ValueError(
                f"{self.partial_path}: write_frame lacks {', '.join(missing)}, which the "
                "recording declares (EpisodeWriterConfig.ground_truth_topics)"
            )

    def close(self, outcome: Outcome | None = None) -> Path:
        """Finish the file and rename it to `<name>.mcap`; return that path.

        `outcome` is the episode's score (None when it was not scored).
        """
        return self._finish(contract.END_STATUS_COMPLETED, outcome)

    def _finish(self, end_status: str, outcome: Outcome | None) -> Path:
        if self._closed:
            return self.final_path
        with atomic_against_stop_signals():
            self._mcap.add_metadata(
                contract.METADATA_OUTCOME, outcome_record(end_status, self.frame_count, outcome)
            )
            self._mcap.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
            self.partial_path.rename(self.final_path)
            self._file.close()
            fsync_path(self.config.folder)
            self._closed = True
        return self.final_path

    def __enter__(self) -> EpisodeWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        """Close cleanly; after an exception (Ctrl-C, SIGTERM) mark the episode interrupted."""
        self._finish(
            contract.END_STATUS_COMPLETED if exc is None else contract.END_STATUS_INTERRUPTED, None
        )


def _declared_frame_codecs(ground_truth_topics: tuple[str, ...]) -> tuple[codecs.TopicCodec, ...]:
    """The paired topics of a recording that declares `ground_truth_topics`."""
    unknown = [topic for topic in ground_truth_topics if topic not in codecs.GROUND_TRUTH_TOPICS]
    if unknown:
        raise ValueError(
            f"ground_truth_topics: {', '.join(unknown)} not among "
            f"{', '.join(codecs.GROUND_TRUTH_TOPICS)}"
        )
    if len(set(ground_truth_topics)) != len(ground_truth_topics):
        raise ValueError(f"ground_truth_topics: {ground_truth_topics} names a topic twice")
    return codecs.frame_codecs(ground_truth_topics)


def _serialized(codec: codecs.TopicCodec, value: Any, log_time_ns: int) -> bytes:
    if not isinstance(value, codec.value_types):
        expected = " or ".join(
            "None" if kind is type(None) else kind.__name__ for kind in codec.value_types
        )
        raise TypeError(f"write_frame: {codec.name} must be {expected}, got {type(value).__name__}")
    return codec.serialize(value, log_time_ns)
