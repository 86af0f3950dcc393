"""Fill the frames between and after keyframes: linear interpolation, then carry-forward.

A keyframe is a frame with a hand-made box. Between two keyframes whose boxes match (same
count and classes, in order) each box is interpolated linearly in the frame index; where they
do not match, the earlier keyframe's boxes are carried. After the last keyframe its boxes
are carried to the end (a static camera). Only frames that were never saved, or hold an
earlier fill's boxes and are not verified, are filled: pre-annotated, imported, hand-made
and verified frames are left as they are.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

from collector.recording.types import BoxPx
from labeler.annotation import BoxSource, FrameAnnotation, LabeledBox
from labeler.label_store import LabelStore

_FILL_SOURCES = frozenset({BoxSource.INTERPOLATED, BoxSource.CARRIED})


def fill_boxes(
    annotations: Mapping[int, FrameAnnotation], frame_count: int
) -> dict[int, tuple[LabeledBox, ...]]:
    """The boxes the fill gives each frame it may fill, from the keyframes in `annotations`."""
    keyframes = sorted(index for index, a in annotations.items() if a.is_keyframe)
    filled: dict[int, tuple[LabeledBox, ...]] = {}
    for start, end in zip(keyframes, [*keyframes[1:], frame_count], strict=True):
        start_boxes = annotations[start].boxes
        end_boxes = annotations[end].boxes if end < frame_count else None
        for index in range(start + 1, end):
            current = annotations.get(index)
            if current is not None and not _fillable(current):
                continue
            if end_boxes is not None and _matching(start_boxes, end_boxes):
                fraction = (index - start) / (end - start)
                filled[index] = tuple(
                    LabeledBox(_lerp(a.box, b.box, fraction), a.class_name, BoxSource.INTERPOLATED)
                    for a, b in zip(start_boxes, end_boxes, strict=True)
                )
            else:
                filled[index] = tuple(
                    LabeledBox(a.box, a.class_name, BoxSource.CARRIED) for a in start_boxes
                )
    return filled


def fill_recording(store: LabelStore, recording: str, frame_count: int) -> int:
    """Fill one recording in the store in one transaction; returns the frames changed."""
    filled = fill_boxes(store.frames(recording), frame_count)

    def apply(current: FrameAnnotation) -> FrameAnnotation | None:
        boxes = filled[current.frame_index]
        if not _fillable(current) or current.boxes == boxes:
            return None
        return replace(current, boxes=boxes)

    return len(store.update_frames(recording, sorted(filled), apply))


def _fillable(annotation: FrameAnnotation) -> bool:
    """Never saved, or unverified with only filled boxes (a frame saved empty stays empty)."""
    if annotation.version == 0:
        return True
    boxes = annotation.boxes
    return not annotation.verified and bool(boxes) and all(b.source in _FILL_SOURCES for b in boxes)


def _matching(a: tuple[LabeledBox, ...], b: tuple[LabeledBox, ...]) -> bool:
    return [box.class_name for box in a] == [box.class_name for box in b]


def _lerp(a: BoxPx, b: BoxPx, fraction: float) -> BoxPx:
    def mix(x: float, y: float) -> float:
        return round(x + (y - x) * fraction, 2)

    return BoxPx(
        mix(a.x_min, b.x_min), mix(a.y_min, b.y_min), mix(a.x_max, b.x_max), mix(a.y_max, b.y_max)
    )
