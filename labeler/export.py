"""Export the labels with their frames as JPEG files: Pascal VOC (LabelImg), YOLO, COCO,
and mask PNGs. Each export is a new folder `<format>-<UTC time>` under the exports folder.

- `voc`: `<frame>.jpg` + `<frame>.xml` side by side, the layout LabelImg opens.
- `yolo`: `<frame>.jpg` + `<frame>.txt` (`class cx cy w h`, normalized) + `classes.txt`.
- `coco`: `images/<frame>.jpg` + `annotations.json` (bbox `[x, y, w, h]`, 0-based pixels).
- `masks`: `<frame>.png`, 255 inside the frame's boxes (every class).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from enum import StrEnum
from pathlib import Path
from typing import Any

import cv2
from tqdm import tqdm

from labeler.annotation import FrameAnnotation
from labeler.frame_source import FrameSource
from labeler.label_store import LabelStore
from labeler.masks import box_mask
from labeler.recording_paths import (
    RecordingPathError,
    frame_image_name,
    resolve_recording_name,
)
from labeler.voc import VocAnnotation, VocObject, voc_xml


class ExportFormat(StrEnum):
    VOC = "voc"
    YOLO = "yolo"
    COCO = "coco"
    MASKS = "masks"


@dataclass(frozen=True)
class ExportResult:
    folder: Path
    frame_count: int
    box_count: int


@dataclass(frozen=True)
class _Frame:
    annotation: FrameAnnotation
    image_name: str
    width_px: int
    height_px: int
    jpeg: bytes


def export_labels(
    recordings_folder: Path,
    store: LabelStore,
    frames: FrameSource,
    export_format: ExportFormat,
    exports_folder: Path,
    *,
    verified_only: bool = False,
    progress: bool = False,
) -> ExportResult:
    """Write every annotated frame (verified ones only with `verified_only`) of every
    recording in the store that is still in the folder; `progress` shows a tqdm bar."""
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%S.%fZ")
    folder = exports_folder / f"{export_format.value}-{stamp}"
    folder.mkdir(parents=True)
    selected = list(_frames(recordings_folder, store, frames, verified_only))
    classes = _class_list(store.classes(), selected)
    if export_format is ExportFormat.COCO:
        (folder / "images").mkdir()
        coco = _coco(selected, classes)
        (folder / "annotations.json").write_text(json.dumps(coco, indent=1))
    for frame in tqdm(selected, desc=f"export {export_format.value}", disable=not progress):
        image_folder = folder / "images" if export_format is ExportFormat.COCO else folder
        if export_format is not ExportFormat.MASKS:
            (image_folder / frame.image_name).write_bytes(frame.jpeg)
        _write_frame_labels(folder, frame, export_format, classes)
    if export_format is ExportFormat.YOLO:
        (folder / "classes.txt").write_text("".join(f"{name}\n" for name in classes))
    box_count = sum(len(frame.annotation.boxes) for frame in selected)
    return ExportResult(folder, len(selected), box_count)


def _frames(
    recordings_folder: Path, store: LabelStore, frames: FrameSource, verified_only: bool
) -> Iterator[_Frame]:
    for recording in store.recordings():
        try:
            path = resolve_recording_name(recordings_folder, recording)
        except RecordingPathError:
            continue  # labels of a recording deleted since are kept, not exported
        width_px, height_px = frames.read(path, lambda r: (r.camera.width_px, r.camera.height_px))
        for index, annotation in store.frames(recording).items():
            if annotation.version == 0 or (verified_only and not annotation.verified):
                continue
            name = frame_image_name(recording, index)
            yield _Frame(annotation, name, width_px, height_px, frames.frame_jpeg(path, index))


def _class_list(project_classes: list[str], frames: list[_Frame]) -> list[str]:
    """The project's classes, then any class a box still uses that was removed since."""
    classes = list(project_classes)
    for frame in frames:
        for labeled in frame.annotation.boxes:
            if labeled.class_name not in classes:
                classes.append(labeled.class_name)
    return classes


def _write_frame_labels(
    folder: Path, frame: _Frame, export_format: ExportFormat, classes: list[str]
) -> None:
    stem = Path(frame.image_name).stem
    boxes = frame.annotation.boxes
    if export_format is ExportFormat.VOC:
        voc = VocAnnotation(
            filename=frame.image_name,
            width_px=frame.width_px,
            height_px=frame.height_px,
            verified=frame.annotation.verified,
            objects=tuple(VocObject(b.class_name, b.box) for b in boxes),
        )
        xml = voc_xml(voc, folder.name, str((folder / frame.image_name).resolve()))
        (folder / f"{stem}.xml").write_bytes(xml)
    elif export_format is ExportFormat.YOLO:
        lines = []
        for labeled in boxes:
            box = labeled.box
            center_x = (box.x_min + box.x_max) / 2 / frame.width_px
            center_y = (box.y_min + box.y_max) / 2 / frame.height_px
            width = (box.x_max - box.x_min) / frame.width_px
            height = (box.y_max - box.y_min) / frame.height_px
            class_id = classes.index(labeled.class_name)
            lines.append(f"{class_id} {center_x:.6f} {center_y:.6f} {width:.6f} {height:.6f}\n")
        (folder / f"{stem}.txt").write_text("".join(lines))
    elif export_format is ExportFormat.MASKS:
        mask = box_mask([b.box for b in boxes], frame.width_px, frame.height_px)
        cv2.imwrite(str(folder / f"{stem}.png"), mask * 255)


def _coco(frames: list[_Frame], classes: list[str]) -> dict[str, Any]:
    images, annotations = [], []
    for image_id, frame in enumerate(frames, start=1):
        images.append(
            {
                "id": image_id,
                "file_name": frame.image_name,
                "width": frame.width_px,
                "height": frame.height_px,
            }
        )
        for labeled in frame.annotation.boxes:
            box = labeled.box
            width, height = box.x_max - box.x_min, box.y_max - box.y_min
            corners = [box.x_min, box.y_min, box.x_max, box.y_min]
            corners += [box.x_max, box.y_max, box.x_min, box.y_max]
            annotations.append(
                {
                    "id": len(annotations) + 1,
                    "image_id": image_id,
                    "category_id": classes.index(labeled.class_name) + 1,
                    "bbox": [box.x_min, box.y_min, width, height],
                    "area": width * height,
                    "segmentation": [corners],
                    "iscrowd": 0,
                }
            )
    return {
        "info": {"description": "avil labeler export"},
        "images": images,
        "annotations": annotations,
        "categories": [
            {"id": i, "name": name, "supercategory": "object"}
            for i, name in enumerate(classes, start=1)
        ],
    }
