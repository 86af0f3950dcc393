"""`trim_recording`: keep frames A to B of a recording, in a new file renamed over the old one.

Frames are numbered as the reader numbers them, 0 to len - 1; both ends are kept. Every
message of the frames kept is copied byte for byte at its exact log time, so the trimmed
recording keeps the camera's cadence in simulation time and the frames' numbers
(`Recording.frame_number`: its first frame is number A), and passes `verify_recording`. The
calibration messages among them are copied too, and one is made from the camera metadata at
the first frame kept when the source has none there. The metadata records are copied, the
outcome's with the new frame count, the number of its first frame (so a recovery of the
trimmed file later counts lost frames from there) and, when one is given, a new outcome (the
operator's score override).

A saved file is never modified in place: the trimmed copy is written beside the output as
`<name>.mcap.trimming.tmp`, synced, checked to open with the frames expected, and renamed
over the output, then the folder is synced. A crash leaves the old file whole (and perhaps
the temporary file, which the next trim of that file overwrites).

Only recordings closed by their writer are trimmed: a partial file is to be recovered first,
a damaged one too, and a recovered one names its lost frames, which a trim would have to
renumber.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import Writer as McapWriter

from collector.recording import codecs, contract
from collector.recording.durable_files import fsync_path
from collector.recording.metadata import outcome_record, software_version
from collector.recording.reader import Recording, open_recording
from collector.recording.types import Outcome, RecordingError
from collector.recording.writer import DEFAULT_COMPRESSION


@dataclass(frozen=True)
class TrimResult:
    path: Path  # the trimmed recording
    first_frame: int  # the first and last frame kept, numbered as in the source
    last_frame: int

    @property
    def frames_kept(self) -> int:
        return self.last_frame - self.first_frame + 1


def trim_recording(
    source: Path,
    first_frame: int,
    last_frame: int,
    *,
    output: Path | None = None,
    outcome: Outcome | None = None,
) -> TrimResult:
    """Keep frames `first_frame` to `last_frame` (both included) of `source` in `output`
    (default: `source` itself, replaced atomically), with `outcome` when given (else the
    source's). Bad frame numbers, fewer than `contract.MIN_EPISODE_FRAMES` frames, a file
    that is not a sound recording closed by its writer, and an `output` that exists (other
    than `source`) are refused with a RecordingError or ValueError naming the file."""
    source = Path(source)
    output = source if output is None else Path(output)
    contract.episode_name(output)  # a ValueError unless it is named <name>.mcap
    if contract.is_partial(output):
        raise ValueError(f"{output}: a trim is written to a recording, not a partial file")
    if output.resolve() != source.resolve() and output.exists():
        raise FileExistsError(f"{output}: exists already")
    with open_recording(source) as recording:
        _check_trimmable(recording, first_frame, last_frame)
        first_ns, last_ns = recording.timestamp_ns(first_frame), recording.timestamp_ns(last_frame)
        metadata = recording.metadata
        camera = recording.camera
        first_number = recording.frame_number(first_frame)
    end_status = metadata.end_status
    assert end_status is not None  # a file closed by its writer has its outcome record
    kept_outcome = metadata.outcome if outcome is None else outcome
    temp = output.with_name(output.name + contract.TRIM_TEMP_SUFFIX)
    frames = last_frame - first_frame + 1
    try:
        with open(source, "rb") as stream, open(temp, "wb") as copy:
            reader = make_reader(stream)
            summary = reader.get_summary()
            if summary is None:
                raise RecordingError(source, "has no summary")
            writer = McapWriter(
                copy, chunk_size=contract.CHUNK_SIZE_BYTES, compression=DEFAULT_COMPRESSION
            )
            writer.start(profile=reader.get_header().profile, library=f"avil {software_version()}")
            schema_ids: dict[int, int] = {}
            channel_ids: dict[int, int] = {}
            for channel_id, channel in sorted(summary.channels.items()):
                schema = summary.schemas[channel.schema_id]
                if schema.id not in schema_ids:
                    schema_ids[schema.id] = writer.register_schema(
                        schema.name, schema.encoding, schema.data
                    )
                channel_ids[channel_id] = writer.register_channel(
                    channel.topic,
                    channel.message_encoding,
                    schema_ids[schema.id],
                    channel.metadata,
                )
            for record in reader.iter_metadata():
                if record.name == contract.METADATA_OUTCOME:
                    continue
                writer.add_metadata(record.name, record.metadata)
            calibration = codecs.CAMERA_CALIBRATION
            calibration_times_ns = {
                message.log_time
                for _, _, message in reader.iter_messages(
                    topics=[calibration.topic], starting_at=first_ns, ending_at=first_ns
                )
            }
            if first_ns not in calibration_times_ns:
                calibration_channel = next(
                    channel_ids[channel_id]
                    for channel_id, channel in summary.channels.items()
                    if channel.topic == calibration.topic
                )
                data = calibration.serialize(camera, first_ns)
                writer.add_message(calibration_channel, first_ns, data, first_ns)
            for _, channel, message in reader.iter_messages(
                starting_at=first_ns, ending_at=last_ns, log_time_order=True
            ):
                writer.add_message(
                    channel_ids[channel.id],
                    message.log_time,
                    message.data,
                    message.publish_time,
                    message.sequence,
                )
            writer.add_metadata(
                contract.METADATA_OUTCOME,
                outcome_record(end_status, frames, kept_outcome, first_number),
            )
            writer.finish()
            copy.flush()
            os.fsync(copy.fileno())
        _check_copy(temp, frames, first_ns, last_ns)
        os.replace(temp, output)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise
    fsync_path(output.parent)
    return TrimResult(output, first_frame, last_frame)


def _check_trimmable(recording: Recording, first_frame: int, last_frame: int) -> None:
    path, count = recording.path, len(recording)
    if contract.is_partial(path):
        raise RecordingError(path, "is a partial file: recover it first (avil-recordings recover)")
    if recording.metadata.recovered:
        raise RecordingError(path, "is a recovered file: it names its lost frames; not trimmed")
    chunks = recording.check_chunks()
    if not chunks.ok:
        raise RecordingError(path, f"{chunks.describe()}: recover it first")
    check_frames_kept(path, count, first_frame, last_frame)


def check_frames_kept(path: Path, frame_count: int, first_frame: int, last_frame: int) -> None:
    """Refuse (ValueError naming `path`) frames outside 0 to `frame_count` - 1, a first frame
    after the last, and fewer than `contract.MIN_EPISODE_FRAMES` frames kept."""
    if not 0 <= first_frame <= last_frame < frame_count:
        raise ValueError(
            f"{path}: frames {first_frame} to {last_frame} are not within its frames "
            f"0 to {frame_count - 1} (first <= last)"
        )
    kept = last_frame - first_frame + 1
    if kept < contract.MIN_EPISODE_FRAMES:
        raise ValueError(
            f"{path}: frames {first_frame} to {last_frame} keep {kept}; a recording keeps at "
            f"least {contract.MIN_EPISODE_FRAMES} (one training sample's history and future)"
        )


def _check_copy(path: Path, frames: int, first_ns: int, last_ns: int) -> None:
    """The copy opens as a recording with the frames expected, at the times expected."""
    with open_recording(path) as copy:
        held = (len(copy), copy.timestamp_ns(0), copy.timestamp_ns(-1))
    if held != (frames, first_ns, last_ns):
        raise RecordingError(
            path, f"the trimmed copy holds {held[0]} frames, {frames} were expected"
        )
