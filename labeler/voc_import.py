"""Import a LabelImg Pascal VOC folder onto the recordings' frames, all or nothing.

A VOC file matches a frame through its image file name as the export writes it
(`labeler.recording_paths.frame_image_name`). Every problem (unreadable XML, no matching
recording or frame, a different image size, an unknown class, a box outside the image, more
boxes than a frame holds, a frame given twice) is reported, and when there is any, nothing
is imported.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from collector.recording.types import RecordingError
from labeler.annotation import (
    MAX_BOXES_PER_FRAME,
    BoxSource,
    FrameAnnotation,
    LabeledBox,
    box_problem,
)
from labeler.frame_source import FrameSource
from labeler.label_store import LabelStore
from labeler.recording_paths import (
    RecordingPathError,
    parse_frame_image_name,
    recording_id,
    resolve_frame_image_name,
)
from labeler.voc import VocAnnotation, VocError, parse_voc


@dataclass(frozen=True)
class VocDocument:
    name: str  # the XML file's name, for messages
    xml: str | bytes  # text (from the page), or a file's bytes in the encoding it declares


@dataclass(frozen=True)
class ImportReport:
    imported_frames: int
    problems: tuple[str, ...]  # one line each; nothing was imported when there are any


def read_voc_folder(folder: Path) -> list[VocDocument]:
    """Every `*.xml` file of a folder, by name, as bytes for the XML parser to decode.
    VocError naming each `*.xml` entry that cannot be read (a directory, a dangling link)."""
    documents, unreadable = [], []
    for path in sorted(folder.glob("*.xml")):
        try:
            documents.append(VocDocument(path.name, path.read_bytes()))
        except OSError as error:
            unreadable.append(f"{path.name}: {error.strerror or type(error).__name__}")
    if unreadable:
        raise VocError(f"{folder}: cannot read {'; '.join(unreadable)}")
    return documents


def import_voc(
    recordings_folder: Path,
    store: LabelStore,
    frames: FrameSource,
    documents: Sequence[VocDocument],
) -> ImportReport:
    classes = set(store.classes())
    planned: dict[tuple[str, int], VocAnnotation] = {}
    problems: list[str] = []
    for document in documents:
        try:
            voc = parse_voc(document.xml)
        except VocError as error:
            problems.append(f"{document.name}: {error}")
            continue
        target, problem = _match(recordings_folder, frames, voc)
        problems += [f"{document.name}: {p}" for p in _box_problems(voc, classes)]
        if problem is not None:
            problems.append(f"{document.name}: {problem}")
        elif target in planned:
            problems.append(f"{document.name}: frame {target[1]} of {target[0]} given twice")
        else:
            planned[target] = voc
    if problems:
        return ImportReport(0, tuple(problems))
    for recording in sorted({name for name, _ in planned}):

        def imported(current: FrameAnnotation, recording: str = recording) -> FrameAnnotation:
            voc = planned[(recording, current.frame_index)]
            boxes = tuple(LabeledBox(o.box, o.class_name, BoxSource.IMPORTED) for o in voc.objects)
            return replace(current, boxes=boxes, verified=voc.verified)

        indices = sorted(index for name, index in planned if name == recording)
        store.update_frames(recording, indices, imported)
    return ImportReport(len(planned), ())


def _match(
    recordings_folder: Path, frames: FrameSource, voc: VocAnnotation
) -> tuple[tuple[str, int], str | None]:
    """The (recording, frame index) a VOC document is for, and why it cannot be, if so."""
    image = parse_frame_image_name(voc.filename)
    if image is None:
        return ("", 0), f"image {voc.filename!r} is not named <recording>_<frame>.jpg"
    target = image.recordings[0], image.frame_index
    try:
        path = resolve_frame_image_name(recordings_folder, image)
        target = recording_id(recordings_folder, path), image.frame_index
        frame_count, width_px, height_px = frames.read(
            path, lambda r: (len(r), r.camera.width_px, r.camera.height_px)
        )
    except (RecordingPathError, RecordingError, OSError) as error:
        return target, f"image {voc.filename!r} matches no readable recording ({error})"
    if image.frame_index >= frame_count:
        return target, f"{target[0]} has no frame {image.frame_index} ({frame_count} frames)"
    if (voc.width_px, voc.height_px) != (width_px, height_px):
        return target, (
            f"image size {voc.width_px}x{voc.height_px} is not the recording's "
            f"{width_px}x{height_px}"
        )
    return target, None


def _box_problems(voc: VocAnnotation, classes: set[str]) -> list[str]:
    if len(voc.objects) > MAX_BOXES_PER_FRAME:
        return [f"{len(voc.objects)} objects, more than the {MAX_BOXES_PER_FRAME} a frame holds"]
    problems = []
    for number, voc_object in enumerate(voc.objects, start=1):
        if voc_object.class_name not in classes:
            problems.append(f"object {number}: unknown class {voc_object.class_name!r}")
        problem = box_problem(voc_object.box, voc.width_px, voc.height_px)
        if problem is not None:
            problems.append(f"object {number}: {problem}")
    return problems
