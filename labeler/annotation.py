"""What an annotation is: labeled boxes on one frame, with where each box came from."""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from collector.recording.types import BoxPx

DEFAULT_CLASS = "bowl"
MAX_CLASS_NAME_CHARS = 64
MAX_BOXES_PER_FRAME = 100  # what one frame holds, from a save or an import
_CONTROL_CHARS = re.compile(r"[\x00-\x1f\x7f]")


class BoxSource(StrEnum):
    """Where a box came from; pre-annotated, hand-made and filled boxes stay distinguishable."""

    PRE = "pre"  # the simulation's ground-truth bowl box
    HAND = "hand"  # drawn or edited by a person (such a frame is a keyframe)
    INTERPOLATED = "interpolated"  # linear between two keyframes
    CARRIED = "carried"  # copied forward from the last keyframe (static camera)
    IMPORTED = "imported"  # from a Pascal VOC file


@dataclass(frozen=True)
class LabeledBox:
    """One box in pixels ((0, 0) top-left, max exclusive) with its class and source."""

    box: BoxPx
    class_name: str
    source: BoxSource

    def to_dict(self) -> dict[str, Any]:
        return {
            "x_min": self.box.x_min,
            "y_min": self.box.y_min,
            "x_max": self.box.x_max,
            "y_max": self.box.y_max,
            "class_name": self.class_name,
            "source": self.source.value,
        }

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> LabeledBox:
        box = BoxPx(
            float(values["x_min"]),
            float(values["y_min"]),
            float(values["x_max"]),
            float(values["y_max"]),
        )
        return cls(box, str(values["class_name"]), BoxSource(values["source"]))


@dataclass(frozen=True)
class FrameAnnotation:
    """The stored annotation of one frame. `version` counts saves (0: never saved)."""

    recording: str  # path relative to the recordings folder, POSIX separators
    frame_index: int
    boxes: tuple[LabeledBox, ...]
    verified: bool
    version: int
    updated_utc: str | None  # ISO 8601, None when never saved

    @property
    def is_keyframe(self) -> bool:
        return any(labeled.source is BoxSource.HAND for labeled in self.boxes)

    def to_dict(self) -> dict[str, Any]:
        return {
            "frame_index": self.frame_index,
            "boxes": [labeled.to_dict() for labeled in self.boxes],
            "verified": self.verified,
            "version": self.version,
            "keyframe": self.is_keyframe,
            "updated_utc": self.updated_utc,
        }


def box_problem(box: BoxPx, width_px: int, height_px: int) -> str | None:
    """Why a box is not a valid box in a width x height image, or None when it is."""
    if not (0 <= box.x_min < box.x_max <= width_px and 0 <= box.y_min < box.y_max <= height_px):
        return (
            f"box ({box.x_min:g}, {box.y_min:g})-({box.x_max:g}, {box.y_max:g}) is empty or "
            f"outside the {width_px}x{height_px} image"
        )
    return None


def class_name_problem(name: str) -> str | None:
    """Why `name` cannot be a class name, or None when it can."""
    if not name.strip():
        return "class name is empty"
    if len(name) > MAX_CLASS_NAME_CHARS:
        return f"class name is longer than {MAX_CLASS_NAME_CHARS} characters"
    if _CONTROL_CHARS.search(name):
        return "class name contains control characters"
    return None
