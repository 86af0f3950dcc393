"""Headless labeling steps: import the simulation's ground-truth bowl boxes as
pre-annotations, and mark frames verified. The whole-pipeline command calls the first two;
the web app calls the store-level pair beneath them."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import replace
from pathlib import Path

from collector.recording import contract
from collector.recording.reader import Recording, open_recording
from collector.recording.types import BoxPx
from labeler.annotation import DEFAULT_CLASS, BoxSource, FrameAnnotation, LabeledBox
from labeler.label_store import LabelStore
from labeler.recording_paths import recording_id
from labeler.sqlite_store import SqliteLabelStore, default_db_path


def preannotate_from_ground_truth(recordings_folder: Path, recording_path: Path) -> int:
    """Give every never-saved frame the recording's ground-truth bowl box (class `bowl`,
    source `pre`; no box where the bowl was out of view). Frames saved before, by hand or
    by an earlier run, are left alone, and so is every frame of a recording without the
    bowl-box topic. Returns the number of frames pre-annotated."""
    name = recording_id(recordings_folder, recording_path)
    with open_recording(recording_path) as recording:
        truth = ground_truth_boxes(recording)
    with SqliteLabelStore(default_db_path(recordings_folder)) as store:
        return preannotate_in_store(store, name, truth)


def verify_frames(
    recordings_folder: Path, recording_path: Path, frame_indices: Iterable[int] | None = None
) -> int:
    """Mark frames verified, their boxes as they are (every frame of the recording when
    `frame_indices` is None). Returns the number of frames that were not verified before."""
    name = recording_id(recordings_folder, recording_path)
    with open_recording(recording_path) as recording:
        frame_count = len(recording)
    indices = range(frame_count) if frame_indices is None else list(frame_indices)
    with SqliteLabelStore(default_db_path(recordings_folder)) as store:
        return verify_in_store(store, name, frame_count, indices)


def ground_truth_boxes(recording: Recording) -> list[BoxPx | None]:
    """The recorded bowl box of every frame (None where the bowl was out of view); no frames
    when the recording has no bowl-box topic (a real camera records none)."""
    if contract.TOPIC_BOWL_BOX not in recording.ground_truth_topics:
        return []
    return [recording.bowl_box(index) for index in range(len(recording))]


def preannotate_in_store(store: LabelStore, recording: str, truth: Sequence[BoxPx | None]) -> int:
    def pre_annotate(current: FrameAnnotation) -> FrameAnnotation | None:
        if current.version != 0:
            return None
        box = truth[current.frame_index]
        boxes = () if box is None else (LabeledBox(box, DEFAULT_CLASS, BoxSource.PRE),)
        return replace(current, boxes=boxes)

    return len(store.update_frames(recording, range(len(truth)), pre_annotate))


def verify_in_store(
    store: LabelStore, recording: str, frame_count: int, frame_indices: Iterable[int]
) -> int:
    indices = list(frame_indices)
    outside = [index for index in indices if not 0 <= index < frame_count]
    if outside:
        raise IndexError(f"{recording}: frames {outside[:5]} outside 0..{frame_count - 1}")

    def verify(current: FrameAnnotation) -> FrameAnnotation | None:
        return None if current.verified else replace(current, verified=True)

    return len(store.update_frames(recording, indices, verify))
