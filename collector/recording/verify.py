"""`verify_recording`: check one file against the whole recording contract.

Beyond what opening a recording checks (MCAP structure, metadata, schemas, every required
topic, one message per frame on each paired topic the file has: the required ones and the
ground truth it was recorded with), verification reads every message: it decodes each one
with the schema stored in the file through the official mcap protobuf decoder, checks the
exact camera cadence (frame k at `contract.frame_log_time_ns`), publish time = log time =
the message's own timestamp, the joint names and order, the calibration against the
metadata, and that every frame decodes, its JPEG to the camera's size.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from google.protobuf.message import DecodeError
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from collector.recording import codecs, contract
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
            problems = [
                *_cadence_problems(recording),
                *_message_problems(recording),
                *_image_problems(recording),
            ]
            recorded = recording.metadata.recorded_frame_count
            if recorded is not None and recorded != len(recording):
                problems.append(
                    f"the writer counted {recorded} frames, the file holds {len(recording)}"
                )
            return VerifyReport(path, len(recording), tuple(problems))
    except RecordingError as error:
        return VerifyReport(path, 0, (error.problem,))


def _cadence_problems(recording: Recording) -> list[str]:
    info = recording.metadata.info
    start_ns, camera_hz = info.log_time_start_ns, info.camera_hz
    first_index = round((recording.timestamp_ns(0) - start_ns) * camera_hz / 1e9)
    for position in range(len(recording)):
        expected_ns = contract.frame_log_time_ns(start_ns, first_index + position, camera_hz)
        actual_ns = recording.timestamp_ns(position)
        if actual_ns != expected_ns:
            return [
                f"broken cadence: frame {position} is at {(actual_ns - start_ns) / 1e6:.3f} ms, "
                f"expected {(expected_ns - start_ns) / 1e6:.3f} ms "
                f"(one frame every {1e3 / camera_hz:.3f} ms at camera_hz {camera_hz:g})"
            ]
    return []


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
        except (McapError, DecodeError, ValueError) as error:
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
