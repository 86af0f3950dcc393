"""The trainer's view of the labels: boxes and filled binary masks per labeled frame.

    from labeler.masks import frame_masks
    masks = frame_masks(Path("recordings"), Path("recordings/ep0001.mcap"), verified_only=True)
    masks[12]  # (H, W) uint8, 1 inside the bowl boxes of frame 12

Only frames with a stored annotation appear; a frame saved with no box (the bowl not in
view) maps to no boxes and an all-zero mask.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from collector.recording.reader import open_recording
from collector.recording.types import BoxPx
from labeler.annotation import DEFAULT_CLASS
from labeler.recording_paths import recording_id
from labeler.sqlite_store import SqliteLabelStore, default_db_path


def frame_boxes(
    recordings_folder: Path,
    recording_path: Path,
    *,
    verified_only: bool = False,
    class_name: str = DEFAULT_CLASS,
) -> dict[int, list[BoxPx]]:
    """Frame index -> the boxes of class `class_name`, in pixels, of every annotated frame
    (only verified frames with `verified_only`)."""
    name = recording_id(recordings_folder, recording_path)
    with SqliteLabelStore(default_db_path(recordings_folder)) as store:
        annotations = store.frames(name)
    return {
        index: [labeled.box for labeled in annotation.boxes if labeled.class_name == class_name]
        for index, annotation in annotations.items()
        if annotation.verified or not verified_only
    }


def frame_masks(
    recordings_folder: Path,
    recording_path: Path,
    *,
    verified_only: bool = False,
    class_name: str = DEFAULT_CLASS,
) -> dict[int, np.ndarray]:
    """Frame index -> (H, W) uint8 mask at the recording's image resolution, 1 inside the
    frame's boxes, for the same frames as `frame_boxes`."""
    boxes_by_frame = frame_boxes(
        recordings_folder, recording_path, verified_only=verified_only, class_name=class_name
    )
    with open_recording(recording_path) as recording:
        width_px, height_px = recording.camera.width_px, recording.camera.height_px
    return {index: box_mask(boxes, width_px, height_px) for index, boxes in boxes_by_frame.items()}


def box_mask(boxes: Sequence[BoxPx], width_px: int, height_px: int) -> np.ndarray:
    """(H, W) uint8 mask with 1 at every pixel whose centre lies inside one of the boxes
    (max exclusive): an integer box covers exactly its pixels."""
    mask = np.zeros((height_px, width_px), dtype=np.uint8)
    for box in boxes:
        clipped = box.clipped(width_px, height_px)
        columns = slice(_first_pixel(clipped.x_min), _first_pixel(clipped.x_max))
        rows = slice(_first_pixel(clipped.y_min), _first_pixel(clipped.y_max))
        mask[rows, columns] = 1
    return mask


def _first_pixel(edge_px: float) -> int:
    """Index of the first pixel whose centre lies at or beyond `edge_px`."""
    return max(0, math.ceil(edge_px - 0.5))
