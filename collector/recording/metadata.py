"""Episode facts as MCAP metadata records (string to string maps), and back.

The records and their keys are named in `collector.recording.contract`. Numbers are written with
`repr`, the scene config one JSON value per top-level key (Foxglove lists them one by one).
"""

from __future__ import annotations

import importlib.metadata
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from collector.recording import codecs
from collector.recording import contract as c
from collector.recording.frame_ranges import FrameRange, format_ranges, parse_ranges
from collector.recording.types import CameraIntrinsics, Outcome, RecordingError


@dataclass(frozen=True)
class EpisodeInfo:
    """What is known about an episode when its recording starts."""

    operator: str  # a person's name, or "expert:<name>" for a scripted expert
    scene_config: dict[str, Any]  # SceneConfig.to_dict()
    camera: CameraIntrinsics
    camera_hz: float  # camera frames per simulated second
    control_hz: float  # joint-target updates per simulated second
    log_time_start_ns: int  # log time of frame index 0
    start_time_utc: str  # wall clock at the start, ISO 8601
    software_version: str
    format_version: int = c.FORMAT_VERSION
    # The ground-truth topics declared (contract.KEY_GROUND_TRUTH_TOPICS); None in a file
    # written before the key was.
    ground_truth_topics: tuple[str, ...] | None = None


@dataclass(frozen=True)
class RecoveryInfo:
    """What the `METADATA_RECOVERY` record of a file rebuilt by recovery says."""

    source_file: str  # the name of the file it was recovered from
    recovered_at_utc: str  # ISO 8601
    # The frames known lost (contract.KEY_LOST_FRAME_RANGES); None in a file recovered by an
    # avil that did not record them.
    lost_frame_ranges: tuple[FrameRange, ...] | None

    @property
    def frames_lost(self) -> int | None:
        if self.lost_frame_ranges is None:
            return None
        return sum(len(frame_range) for frame_range in self.lost_frame_ranges)

    def describe(self) -> str:
        """One line for listings: `recovered, 7 frames lost (140-146)`."""
        lost = self.frames_lost
        if lost is None:
            return "recovered"
        if lost == 0:
            return "recovered, no frame lost"
        noun = "frame" if lost == 1 else "frames"
        return f"recovered, {lost} {noun} lost ({format_ranges(self.lost_frame_ranges or ())})"


@dataclass(frozen=True)
class RecordingMetadata:
    """Everything the metadata records of a recording say."""

    info: EpisodeInfo
    end_status: str | None  # one of contract.END_STATUSES; None when recovered from a partial
    # As the writer counted at close (lost frames included in a recovered file); None when
    # recovered from a partial file.
    recorded_frame_count: int | None
    outcome: Outcome | None  # None when not scored, interrupted, or recovered from a partial
    recovery: RecoveryInfo | None  # None unless the file was rebuilt by recovery
    first_frame_number: int = 0  # the writer's number of frame 0: above 0 once trimmed

    @property
    def recovered(self) -> bool:
        return self.recovery is not None


def software_version() -> str:
    """The installed avil version, or "unknown" when run from a source tree."""
    try:
        return importlib.metadata.version("avil")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def utc_now_iso() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def start_records(info: EpisodeInfo) -> dict[str, dict[str, str]]:
    """The metadata records written when a recording opens, by record name."""
    camera = info.camera
    return {
        c.METADATA_RECORDING: {
            c.KEY_FORMAT_VERSION: str(info.format_version),
            c.KEY_SOFTWARE_VERSION: info.software_version,
            c.KEY_OPERATOR: info.operator,
            c.KEY_START_TIME_UTC: info.start_time_utc,
            c.KEY_LOG_TIME_START_NS: str(info.log_time_start_ns),
            **(
                {}
                if info.ground_truth_topics is None
                else {c.KEY_GROUND_TRUTH_TOPICS: ",".join(info.ground_truth_topics)}
            ),
        },
        c.METADATA_SCENE_CONFIG: {
            key: json.dumps(value) for key, value in info.scene_config.items()
        },
        c.METADATA_CAMERA: {
            c.KEY_WIDTH_PX: str(camera.width_px),
            c.KEY_HEIGHT_PX: str(camera.height_px),
            c.KEY_FX_PX: repr(float(camera.fx_px)),
            c.KEY_FY_PX: repr(float(camera.fy_px)),
            c.KEY_CX_PX: repr(float(camera.cx_px)),
            c.KEY_CY_PX: repr(float(camera.cy_px)),
            c.KEY_FRAME_ID: c.CAMERA_FRAME_ID,
        },
        c.METADATA_RATES: {
            c.KEY_CAMERA_HZ: repr(float(info.camera_hz)),
            c.KEY_CONTROL_HZ: repr(float(info.control_hz)),
        },
    }


def outcome_record(
    end_status: str, frame_count: int, outcome: Outcome | None, first_frame: int = 0
) -> dict[str, str]:
    """The `METADATA_OUTCOME` record written at a clean close (or by a trim, which keeps the
    frames numbered from `first_frame`)."""
    record = {c.KEY_END_STATUS: end_status, c.KEY_FRAME_COUNT: str(frame_count)}
    if first_frame:
        record[c.KEY_FIRST_FRAME] = str(first_frame)
    if outcome is not None:
        record[c.KEY_SCORE] = repr(float(outcome.score))
        if outcome.score_override is not None:
            record[c.KEY_SCORE_OVERRIDE] = repr(float(outcome.score_override))
    return record


def recovery_record(source_file: str, lost_frame_ranges: tuple[FrameRange, ...]) -> dict[str, str]:
    """The `METADATA_RECOVERY` record of a file rebuilt from `source_file`."""
    return {
        c.KEY_RECOVERED: "true",
        c.KEY_SOURCE_FILE: source_file,
        c.KEY_RECOVERED_AT_UTC: utc_now_iso(),
        c.KEY_FRAMES_LOST: str(sum(len(frame_range) for frame_range in lost_frame_ranges)),
        c.KEY_LOST_FRAME_RANGES: format_ranges(lost_frame_ranges),
    }


def parse_metadata(records: Mapping[str, Mapping[str, str]], path: Path) -> RecordingMetadata:
    """Read the records of `path` (by name); a missing or malformed one is a RecordingError."""
    if c.METADATA_RECORDING not in records:
        raise RecordingError(path, f"not an avil recording (no {c.METADATA_RECORDING!r} metadata)")
    version = _field(records, c.METADATA_RECORDING, c.KEY_FORMAT_VERSION, int, path)
    if version not in c.READABLE_FORMAT_VERSIONS:
        newest = max(c.READABLE_FORMAT_VERSIONS)
        why = "newer than this avil reads" if version > newest else "unknown"
        raise RecordingError(
            path, f"recording format version {version} is {why} (this avil reads up to {newest})"
        )

    def field(record: str, key: str, parse: Any = str) -> Any:
        return _field(records, record, key, parse, path)

    camera = CameraIntrinsics(
        field(c.METADATA_CAMERA, c.KEY_WIDTH_PX, int),
        field(c.METADATA_CAMERA, c.KEY_HEIGHT_PX, int),
        field(c.METADATA_CAMERA, c.KEY_FX_PX, float),
        field(c.METADATA_CAMERA, c.KEY_FY_PX, float),
        field(c.METADATA_CAMERA, c.KEY_CX_PX, float),
        field(c.METADATA_CAMERA, c.KEY_CY_PX, float),
    )
    info = EpisodeInfo(
        operator=field(c.METADATA_RECORDING, c.KEY_OPERATOR),
        scene_config={
            key: _parse(json.loads, value, c.METADATA_SCENE_CONFIG, key, path)
            for key, value in records.get(c.METADATA_SCENE_CONFIG, {}).items()
        },
        camera=camera,
        camera_hz=field(c.METADATA_RATES, c.KEY_CAMERA_HZ, float),
        control_hz=field(c.METADATA_RATES, c.KEY_CONTROL_HZ, float),
        log_time_start_ns=field(c.METADATA_RECORDING, c.KEY_LOG_TIME_START_NS, int),
        start_time_utc=field(c.METADATA_RECORDING, c.KEY_START_TIME_UTC),
        software_version=field(c.METADATA_RECORDING, c.KEY_SOFTWARE_VERSION),
        format_version=version,
        ground_truth_topics=_ground_truth_topics(records, path),
    )
    for key, value in ((c.KEY_CAMERA_HZ, info.camera_hz), (c.KEY_CONTROL_HZ, info.control_hz)):
        if not (math.isfinite(value) and value > 0):
            raise RecordingError(
                path, f"metadata {c.METADATA_RATES}.{key} must be > 0, got {value}"
            )
    if camera.width_px <= 0 or camera.height_px <= 0:
        raise RecordingError(
            path, f"camera size {camera.width_px}x{camera.height_px} px must be positive"
        )
    if not all(map(math.isfinite, (camera.fx_px, camera.fy_px, camera.cx_px, camera.cy_px))):
        raise RecordingError(path, f"metadata {c.METADATA_CAMERA} holds a non-finite intrinsic")
    end = records.get(c.METADATA_OUTCOME)
    end_status = None if end is None else field(c.METADATA_OUTCOME, c.KEY_END_STATUS)
    if end_status is not None and end_status not in c.END_STATUSES:
        raise RecordingError(
            path, f"metadata {c.METADATA_OUTCOME}.{c.KEY_END_STATUS} = {end_status!r} is unknown"
        )
    outcome = None
    if end is not None and c.KEY_SCORE in end:
        override = end.get(c.KEY_SCORE_OVERRIDE)
        outcome = Outcome(
            field(c.METADATA_OUTCOME, c.KEY_SCORE, float),
            None if override is None else field(c.METADATA_OUTCOME, c.KEY_SCORE_OVERRIDE, float),
        )
    return RecordingMetadata(
        info=info,
        end_status=end_status,
        recorded_frame_count=None
        if end is None
        else field(c.METADATA_OUTCOME, c.KEY_FRAME_COUNT, int),
        outcome=outcome,
        recovery=_recovery_info(records, path),
        first_frame_number=0
        if end is None or c.KEY_FIRST_FRAME not in end
        else field(c.METADATA_OUTCOME, c.KEY_FIRST_FRAME, int),
    )


def _ground_truth_topics(
    records: Mapping[str, Mapping[str, str]], path: Path
) -> tuple[str, ...] | None:
    text = records[c.METADATA_RECORDING].get(c.KEY_GROUND_TRUTH_TOPICS)
    if text is None:
        return None
    topics = tuple(text.split(",")) if text else ()
    known = [codec.topic for codec in codecs.recorded_codecs(topics) if not codec.required]
    if list(topics) != known:
        raise RecordingError(
            path,
            f"metadata {c.METADATA_RECORDING}.{c.KEY_GROUND_TRUTH_TOPICS} = {_shown(text)} is "
            "not ground-truth topics in table order",
        )
    return topics


def _recovery_info(records: Mapping[str, Mapping[str, str]], path: Path) -> RecoveryInfo | None:
    record = records.get(c.METADATA_RECOVERY)
    if record is None or record.get(c.KEY_RECOVERED) != "true":
        return None
    ranges = None
    if c.KEY_LOST_FRAME_RANGES in record or c.KEY_FRAMES_LOST in record:
        ranges = _field(records, c.METADATA_RECOVERY, c.KEY_LOST_FRAME_RANGES, parse_ranges, path)
        frames_lost = _field(records, c.METADATA_RECOVERY, c.KEY_FRAMES_LOST, int, path)
        if frames_lost != sum(len(frame_range) for frame_range in ranges):
            raise RecordingError(
                path,
                f"metadata {c.METADATA_RECOVERY}.{c.KEY_FRAMES_LOST} = {frames_lost} does not "
                f"count the frames of {c.KEY_LOST_FRAME_RANGES} = {format_ranges(ranges)!r}",
            )
    return RecoveryInfo(
        source_file=_field(records, c.METADATA_RECOVERY, c.KEY_SOURCE_FILE, str, path),
        recovered_at_utc=_field(records, c.METADATA_RECOVERY, c.KEY_RECOVERED_AT_UTC, str, path),
        lost_frame_ranges=ranges,
    )


def _field(
    records: Mapping[str, Mapping[str, str]], record: str, key: str, parse: Any, path: Path
) -> Any:
    value = records.get(record, {}).get(key)
    if value is None:
        raise RecordingError(path, f"metadata {record!r} lacks {key!r}")
    return _parse(parse, value, record, key, path)


def _parse(parse: Any, value: str, record: str, key: str, path: Path) -> Any:
    try:
        return parse(value)
    except ValueError as error:
        raise RecordingError(
            path,
            f"metadata {record}.{key if key.isidentifier() else _shown(key)} = {_shown(value)} "
            "is malformed",
        ) from error


def _shown(text: str, limit: int = 60) -> str:
    """`text` quoted for an error message, its escapes visible, cut after `limit` characters
    (a damaged file's keys and values can be any bytes)."""
    return repr(text) if len(text) <= limit else f"{text[:limit]!r}..."
