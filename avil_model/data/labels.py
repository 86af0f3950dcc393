"""Bowl labels of a recording, from the labeler's public mask API, at image resolution."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from collector.recording.types import BoxPx
from labeler.masks import frame_boxes, frame_masks


@dataclass(frozen=True)
class FrameLabel:
    """The labeled bowl of one frame."""

    mask: np.ndarray  # (height_px, width_px) uint8, 1 inside the bowl
    boxes: tuple[BoxPx, ...]  # the labeled bowl boxes, in image pixels


def recording_labels(
    recordings_folder: Path, recording_path: Path, *, verified_only: bool = False
) -> dict[int, FrameLabel]:
    """Every labeled frame of one recording, by frame index."""
    masks = frame_masks(recordings_folder, recording_path, verified_only=verified_only)
    boxes = frame_boxes(recordings_folder, recording_path, verified_only=verified_only)
    return {
        index: FrameLabel(np.asarray(mask, dtype=np.uint8), tuple(boxes.get(index, ())))
        for index, mask in masks.items()
    }
