"""Request bodies of the labeler API, with their limits. Fields are strict: a number is a
JSON number (finite), a flag `true` or `false`, a text a JSON string; `"yes"`, `1` for a
flag or `"3"` for a number are refused, as are unknown fields. Enumerations take their
values' strings."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from collector.recording.types import BoxPx
from labeler.annotation import (
    MAX_BOXES_PER_FRAME,
    MAX_CLASS_NAME_CHARS,
    BoxSource,
    LabeledBox,
    box_problem,
)
from labeler.export import ExportFormat


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


class EmptyBody(_Body):
    """`{}`: the action takes no arguments (a JSON body keeps it a non-simple request)."""


class BoxBody(_Body):
    x_min: float  # pixels, (0, 0) at the image's top-left corner, max exclusive
    y_min: float
    x_max: float
    y_max: float
    class_name: str = Field(max_length=MAX_CLASS_NAME_CHARS)
    source: BoxSource = Field(strict=False)  # the value's string, as JSON carries it

    def labeled(self) -> LabeledBox:
        box = BoxPx(self.x_min, self.y_min, self.x_max, self.y_max)
        return LabeledBox(box, self.class_name, self.source)


class FrameSaveBody(_Body):
    boxes: list[BoxBody] = Field(max_length=MAX_BOXES_PER_FRAME)
    verified: bool
    base_version: int = Field(ge=0)  # the version the edit was made on (0: never saved)

    def labeled_boxes(self) -> list[LabeledBox]:
        return [box.labeled() for box in self.boxes]

    def problems(self, width_px: int, height_px: int, classes: list[str]) -> list[str]:
        """Why the boxes cannot be saved on a width x height frame with these classes."""
        problems = []
        for number, box in enumerate(self.labeled_boxes(), start=1):
            problem = box_problem(box.box, width_px, height_px)
            if problem is not None:
                problems.append(f"box {number}: {problem}")
            if box.class_name not in classes:
                problems.append(f"box {number}: unknown class {box.class_name!r}")
        return problems


class VerifyRangeBody(_Body):
    first: int = Field(ge=0)  # frame indices, both included
    last: int = Field(ge=0)


class ClassesBody(_Body):
    classes: list[str] = Field(max_length=100)  # the first one is the default class


class RecoverBody(_Body):
    name: str = Field(max_length=1000)  # a `*.partial.mcap` file in the recordings folder


class ExportBody(_Body):
    format: ExportFormat = Field(strict=False)
    verified_only: bool = False


class VocDocumentBody(_Body):
    name: str = Field(max_length=1000)
    xml: str


class ImportVocBody(_Body):
    documents: list[VocDocumentBody] = Field(max_length=100_000)
