"""Property-based damage of a real recording: random truncations, byte flips and chunk drops
of files written by the real writer (a crash's partial file and a finished one).

For every damaged file: the reader, the chunk check and verify raise nothing but a one-line
RecordingError; recovery either refuses with one and leaves the file as it was, or writes a
file that verifies, holds every frame of the chunks the damage left intact (counted from the
undamaged file's layout, `recording_layout`, and where the damage was put), each as written,
and names the others as lost. The damaged input is never changed: it stays in place, or is
kept byte for byte as `.mcap.broken`, or (a partial file whose only damage is a cut-off end)
is removed once the recovered file is in place.
"""

from __future__ import annotations

import functools
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from collector.recording import codecs, contract
from collector.recording.reader import open_recording
from collector.recording.recovery import recover_damaged, recover_partial
from collector.recording.types import RecordingError
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from tests.recording_helpers import (
    RecordingLayout,
    camera,
    flipped,
    frame_values,
    gradient_rgb,
    recording_layout,
    without_chunks,
    writer_config,
)

FRAMES = 60  # 9 chunks of at most 7 frames (the writer's 0.25 s at 30 Hz)
PARTIAL_FRAMES = 45  # written when the partial file is copied: 6 finished chunks
WIDTH_PX, HEIGHT_PX = 96, 72
SETTINGS = settings(deadline=None, derandomize=True, database=None)  # sized to ~20 s in all


@dataclass(frozen=True)
class Source:
    """An undamaged file and its layout."""

    data: bytes = field(repr=False)
    layout: RecordingLayout = field(repr=False)
    partial: bool

    @property
    def file_name(self) -> str:
        return "episode.partial.mcap" if self.partial else "episode.mcap"


@dataclass(frozen=True)
class Damage:
    """A damaged copy of a source and what recovery must make of it."""

    description: str
    data: bytes = field(repr=False)
    intact_frames: set[int]  # frames wholly in chunks the damage did not touch
    must_recover: bool  # False: a refusal is allowed (the metadata is damaged, or no frame is left)
    frame_count: int | None  # the writer's count, where the damage left its record intact
    may_remove_partial: bool  # the damage leaves nothing but a cut-off end to keep
    detectable: bool  # a reader can tell: a CRC-covered byte changed, or the file's structure

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:
        printer.text(repr(self))  # how Hypothesis prints a failing draw: without the bytes


@functools.cache
def written() -> dict[str, Source]:
    """The partial file (copied while the writer ran) and the finished recording, written
    once for the module."""
    with tempfile.TemporaryDirectory() as folder:
        config = writer_config(Path(folder), camera=camera(WIDTH_PX, HEIGHT_PX))
        with EpisodeWriter(config) as writer:
            for index in range(FRAMES):
                rgb = gradient_rgb(index, WIDTH_PX, HEIGHT_PX)
                writer.write_frame(index, rgb=rgb, **frame_values(index))
                if index + 1 == PARTIAL_FRAMES:
                    partial = writer.partial_path.read_bytes()
            finished = writer.close().read_bytes()
    assert finished.startswith(partial)  # the writer only appends
    sources = {
        "partial": Source(partial, recording_layout(partial, PARTIAL_FRAMES), partial=True),
        "finished": Source(finished, recording_layout(finished, FRAMES), partial=False),
    }
    assert len(sources["finished"].layout.chunks) == 9
    assert len(sources["partial"].layout.frame_chunks) == 42
    return sources


def truncation(source: Source, cut: int) -> Damage:
    layout = source.layout
    intact = layout.chunks_within(cut)
    return Damage(
        description=f"cut at byte {cut} of {len(source.data)}",
        data=source.data[:cut],
        intact_frames=layout.frames_in(intact),
        must_recover=bool(layout.frames_in(intact)),
        frame_count=_writer_count(source, lambda start, end: end <= cut),
        may_remove_partial=True,
        detectable=True,
    )


def flips(source: Source, flips_: list[tuple[int, int]]) -> Damage:
    layout = source.layout
    offsets = [offset for offset, _ in flips_]
    intact = set(range(len(layout.chunks))) - layout.chunks_touching(offsets)
    return Damage(
        description=f"flips (offset, mask) {flips_}",
        data=flipped(source.data, flips_),
        intact_frames=layout.frames_in(intact),
        must_recover=not layout.touches_unprotected(offsets) and bool(layout.frames_in(intact)),
        frame_count=_writer_count(
            source, lambda start, end: not any(start <= offset < end for offset in offsets)
        ),
        may_remove_partial=not layout.crc_covered_chunks_touching(offsets),
        detectable=bool(layout.crc_covered_chunks_touching(offsets)),
    )


def chunk_drop(source: Source, dropped: set[int]) -> Damage:
    layout = source.layout
    intact = set(range(len(layout.chunks))) - dropped
    return Damage(
        description=f"chunks {sorted(dropped)} dropped",
        data=without_chunks(source.data, layout, dropped),
        intact_frames=layout.frames_in(intact),
        must_recover=bool(layout.frames_in(intact)),
        frame_count=_writer_count(source, lambda start, end: True),
        may_remove_partial=True,
        detectable=True,
    )


def _writer_count(source: Source, intact: Callable[[int, int], bool]) -> int | None:
    """FRAMES when the source has the writer's outcome record and the damage left it intact."""
    span = source.layout.metadata_spans.get(contract.METADATA_OUTCOME)
    return FRAMES if span is not None and intact(*span) else None


@st.composite
def damages(draw: st.DrawFn, source: Source) -> Damage:
    """A truncation, byte flips (anywhere, or at the start of a record, where the lengths
    are), or dropped chunks of `source`."""
    size, layout = len(source.data), source.layout
    kind = draw(st.sampled_from(["truncation", "flips", "drop"]))
    if kind == "truncation":
        return truncation(source, draw(st.integers(0, size - 1)))
    if kind == "drop":
        numbers = st.integers(0, len(layout.chunks) - 1)
        return chunk_drop(source, draw(st.sets(numbers, min_size=1, max_size=3)))
    anywhere = st.integers(0, size - 1)
    at_a_record_start = st.sampled_from(layout.records).flatmap(
        lambda record: st.integers(record[1], min(record[1] + 24, record[2] - 1))
    )
    offsets = st.one_of(anywhere, at_a_record_start)
    flip = st.tuples(offsets, st.integers(1, 255))
    return flips(
        source, draw(st.lists(flip, min_size=1, max_size=6, unique_by=lambda flip: flip[0]))
    )


@settings(SETTINGS, max_examples=200)
@given(case=st.data())
def test_recovery_of_a_damaged_partial_file(case: st.DataObject):
    source = written()["partial"]
    _check_recovery(source, case.draw(damages(source)))


@settings(SETTINGS, max_examples=200)
@given(case=st.data())
def test_recovery_of_a_damaged_finished_recording(case: st.DataObject) -> None:
    source = written()["finished"]
    _check_recovery(source, case.draw(damages(source)))


@settings(SETTINGS, max_examples=300)
@given(case=st.data())
def test_reading_a_damaged_recording(case: st.DataObject) -> None:
    source = written()["finished"]
    damage = case.draw(damages(source))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / source.file_name
        path.write_bytes(damage.data)
        try:
            recording = open_recording(path)
        except RecordingError as error:
            _assert_one_line(error, path)
        else:
            with recording:
                _read_everything(recording, path)
        report = verify_recording(path)
        assert all("\n" not in problem for problem in report.problems)
        assert not (damage.detectable and report.ok)
        assert path.read_bytes() == damage.data


@settings(SETTINGS, max_examples=100)
@given(case=st.data())
def test_the_chunk_check_names_the_chunks_a_flip_damaged(case: st.DataObject) -> None:
    source = written()["finished"]
    layout = source.layout
    in_a_chunk = st.sampled_from(layout.chunks).flatmap(
        lambda chunk: st.integers(chunk.records_start, chunk.end - 1)
    )
    flip = st.tuples(in_a_chunk, st.integers(1, 255))
    flips_ = case.draw(st.lists(flip, min_size=1, max_size=4, unique_by=lambda flip: flip[0]))
    damage = flips(source, flips_)
    touched = layout.chunks_touching([offset for offset, _ in flips_])
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / source.file_name
        path.write_bytes(damage.data)
        with open_recording(path) as recording:
            check = recording.check_chunks()
            assert {chunk.offset for chunk in check.damaged} == {
                layout.chunks[number].start for number in touched
            }
            damaged_frames = {n for r in check.damaged_frames for n in range(r.first, r.last + 1)}
            assert damaged_frames == set(range(FRAMES)) - damage.intact_frames
            for position in damage.intact_frames:
                assert recording.frame_jpeg(position) == _written_jpeg(layout, position)


def _check_recovery(source: Source, damage: Damage) -> None:
    with tempfile.TemporaryDirectory() as folder_name:
        folder = Path(folder_name)
        path = folder / source.file_name
        path.write_bytes(damage.data)
        recover = recover_partial if source.partial else recover_damaged
        try:
            result = recover(path)
        except RecordingError as error:
            _assert_one_line(error, path)
            sound = "nothing to recover" in str(error)
            assert not damage.must_recover or sound
            if sound:
                with open_recording(path) as recording:
                    assert recording.check_chunks().ok
            assert [entry.name for entry in folder.iterdir()] == [path.name]
            assert path.read_bytes() == damage.data
            return
        recovered = folder / "episode.mcap"
        kept = folder / "episode.mcap.broken"
        assert result.recording_path == recovered
        assert sorted(entry.name for entry in folder.iterdir()) == sorted(
            [recovered.name] + ([kept.name] if kept.exists() else [])
        )
        if kept.exists():
            assert result.kept_as == kept and kept.read_bytes() == damage.data
        else:
            assert source.partial and damage.may_remove_partial
        assert verify_recording(recovered).problems == ()
        with open_recording(recovered) as recording:
            frame_numbers = [recording.frame_number(i) for i in range(len(recording))]
            assert damage.intact_frames <= set(frame_numbers)
            for position, number in enumerate(frame_numbers):
                assert recording.frame_jpeg(position) == _written_jpeg(source.layout, number)
            assert recording.metadata.recovery is not None
            lost = recording.metadata.recovery.lost_frame_ranges or ()
            lost_numbers = {n for r in lost for n in range(r.first, r.last + 1)}
            frame_count = damage.frame_count or max(frame_numbers) + 1
            assert lost_numbers == set(range(frame_count)) - set(frame_numbers)
            assert result.frames_recovered == len(recording)


def _written_jpeg(layout: RecordingLayout, frame_index: int) -> bytes:
    return codecs.CAMERA_IMAGE.parse(
        layout.frame_messages[frame_index][contract.TOPIC_CAMERA_IMAGE]
    )


def _read_everything(recording, path: Path) -> None:
    for position in range(len(recording)):
        try:
            recording.frame(position)
        except RecordingError as error:
            _assert_one_line(error, path)
    try:
        for _ in recording.iter_frames():
            pass
    except RecordingError as error:
        _assert_one_line(error, path)
    check = recording.check_chunks()
    assert "\n" not in check.describe()


def _assert_one_line(error: RecordingError, path: Path) -> None:
    message = str(error)
    assert message.startswith(f"{path}: ") and "\n" not in message
