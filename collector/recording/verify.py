"""`verify_recording`: check one file against the whole recording contract.

Beyond what opening a recording checks (MCAP structure, metadata, schemas, every required
topic, one message per frame on each paired topic the file has: the required ones and the
ground truth it was recorded with), verification reads every chunk against its CRC and every
message: it decodes each one with the schema stored in the file through the official mcap
protobuf decoder, checks the exact camera cadence (frame k at `contract.frame_log_time_ns`),
publish time = log time = the message's own timestamp, the joint names and order, the
calibration against the metadata, the declared ground truth against the channels, that every
frame decodes, its JPEG to the camera's size, and the frame count against the writer's. A
recovered file's frames skip exactly the frames its recovery record names as lost, which its
frame count includes.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from google.protobuf.message import DecodeError
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from collector.recording import codecs, contract
from collector.recording.frame_ranges import FrameRange
from collector.recording.reader import Recording, open_recording
from collector.recording.types import RecordingError


@dataclass(frozen=True)
class VerifyReport:
    path: Path
    frame_count: int
    problems: tuple[str, ...]  # one line each; empty when the file follows the contract

    @property
    def ok(self) -> bool:
        return not self.problems


def verify_recording(path: Path) -> VerifyReport:
    """Check `path`; problems are reported, never raised (a missing file is an OSError)."""
    try:
        with open_recording(path) as recording:
            chunks = recording.check_chunks()
            if not chunks.ok:
                return VerifyReport(path, len(recording), (chunks.describe(),))
            problems = [
                *_declaration_problems(recording),
                *_cadence_problems(recording),
                *_frame_count_problems(recording),
                *_message_problems(recording),
                *_image_problems(recording),
            ]
            return VerifyReport(path, len(recording), tuple(problems))
    except RecordingError as error:
        return VerifyReport(path, 0, (error.problem,))


def _declaration_problems(recording: Recording) -> list[str]:
    """The ground truth the metadata declares is the ground truth the file has channels for."""
    declared = recording.metadata.info.ground_truth_topics
    if declared is None or declared == recording.ground_truth_topics:
        return []
    return [
        f"the metadata declares the ground truth {', '.join(declared) or 'none'}, the file has "
        f"{', '.join(recording.ground_truth_topics) or 'none'}"
    ]


def _cadence_problems(recording: Recording) -> list[str]:
    """Frame k at its exact log time; a recovered file's frame indices start at its first
    frame's number (0 unless it was trimmed before) and skip the lost ones, any other file's
    follow on from its first frame."""
    info = recording.metadata.info
    start_ns, camera_hz = info.log_time_start_ns, info.camera_hz
    lost = _lost_frame_ranges(recording)
    expected_indices = _indices_skipping(
        recording.metadata.first_frame_number if lost is not None else recording.frame_number(0),
        lost or (),
    )
    for position, expected_index in zip(range(len(recording)), expected_indices, strict=False):
        expected_ns = contract.frame_log_time_ns(start_ns, expected_index, camera_hz)
        actual_ns = recording.timestamp_ns(position)
        if actual_ns != expected_ns:
            return [
                f"broken cadence: frame {position} is at {(actual_ns - start_ns) / 1e6:.3f} ms, "
                f"expected {(expected_ns - start_ns) / 1e6:.3f} ms "
                f"(one frame every {1e3 / camera_hz:.3f} ms at camera_hz {camera_hz:g}"
                + (", lost frames skipped)" if lost else ")")
            ]
    return []


def _frame_count_problems(recording: Recording) -> list[str]:
    recorded = recording.metadata.recorded_frame_count
    lost = _lost_frame_ranges(recording)
    frames_lost = sum(len(frame_range) for frame_range in lost or ())
    if lost and recorded is None and lost[-1].last > recording.frame_number(len(recording) - 1):
        return [f"frames {lost[-1]} are named lost but follow the last frame of the file"]
    if recorded is None or (recording.metadata.recovered and lost is None):
        return []
    if recorded != len(recording) + frames_lost:
        held = f"{len(recording)}" + (f" and names {frames_lost} lost" if lost else "")
        return [f"the writer counted {recorded} frames, the file holds {held}"]
    return []


def _lost_frame_ranges(recording: Recording) -> tuple[FrameRange, ...] | None:
    """The frames a recovered file names as lost; None for other files, and for a file
    recovered by an avil that did not name them."""
    recovery = recording.metadata.recovery
    return None if recovery is None else recovery.lost_frame_ranges


def _indices_skipping(first: int, ranges: tuple[FrameRange, ...]) -> Iterator[int]:
    """first, first + 1, ... without the indices of `ranges` (sorted, disjoint)."""
    index = first
    for frame_range in ranges:
        while index < frame_range.first:
            yield index
            index += 1
        index = max(index, frame_range.last + 1)
    yield from itertools.count(index)


def _message_problems(recording: Recording) -> list[str]:
    problems: list[str] = []
    calibrations = 0
    with open(recording.path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        try:
            for _, channel, message, decoded in reader.iter_decoded_messages():
                if channel.topic not in codecs.CODEC_BY_TOPIC:
                    continue
                where = f"{channel.topic} at log time {message.log_time} ns"
                if message.publish_time != message.log_time:
                    problems.append(f"{where}: publish time {message.publish_time} ns differs")
                if decoded.DESCRIPTOR.fields_by_name.get("timestamp") is not None and (
                    decoded.timestamp.ToNanoseconds() != message.log_time
                ):
                    problems.append(f"{where}: message timestamp differs from its log time")
                if channel.topic == contract.TOPIC_JOINT_STATES:
                    names = tuple(joint.name for joint in decoded.joints)
                    if names != contract.JOINT_NAMES:
                        problems.append(f"{where}: joints {names} are not contract.JOINT_NAMES")
                if channel.topic == contract.TOPIC_CAMERA_CALIBRATION:
                    calibrations += 1
                    if codecs.CAMERA_CALIBRATION.decode(decoded) != recording.camera:
                        problems.append(f"{where}: calibration differs from the camera metadata")
                if len(problems) >= 10:
                    return [*problems, "(stopped after 10 problems)"]
        except (McapError, DecodeError, ValueError, TypeError) as error:
            # TypeError: the decoder cannot build the file's schema into a descriptor pool
            problems.append(f"the official mcap protobuf reader failed: {error}")
    if calibrations == 0:
        problems.append(f"no {contract.TOPIC_CAMERA_CALIBRATION} message")
    return problems


def _image_problems(recording: Recording) -> list[str]:
    expected_shape = (recording.camera.height_px, recording.camera.width_px, 3)
    for frame in recording.iter_frames():
        try:
            shape = frame.rgb().shape
        except ValueError as error:
            return [f"frame {frame.index}: {error}"]
        if shape != expected_shape:
            return [f"frame {frame.index}: image is {shape}, the camera {expected_shape}"]
    return []
