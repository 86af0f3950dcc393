"""Changing a recording's labels: saving one frame's boxes (409 on a stale version, through
the app's `VersionConflict` handler), filling between keyframes, verifying a range,
pre-annotating from the ground truth; and the project's class list."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException
from fastapi.responses import JSONResponse

from labeler.annotation import class_name_problem
from labeler.api_models import ClassesBody, EmptyBody, FrameSaveBody, VerifyRangeBody
from labeler.fill import fill_recording
from labeler.preannotate import ground_truth_boxes, preannotate_in_store, verify_in_store
from labeler.routes.responses import uncached_json
from labeler.routes.state import LabelerDep

router = APIRouter()


@router.put("/api/recordings/{name:path}/frames/{index}")
def save_frame(name: str, index: int, body: FrameSaveBody, state: LabelerDep) -> JSONResponse:
    name, path = state.resolve(name)
    shape = state.frame_shape(name, path, index)
    problems = body.problems(shape.width_px, shape.height_px, state.store.classes())
    if problems:
        raise HTTPException(422, "; ".join(problems))
    saved = state.store.save(
        name, index, body.labeled_boxes(), verified=body.verified, base_version=body.base_version
    )
    return uncached_json(saved.to_dict())


@router.post("/api/recordings/{name:path}/fill")
def fill(name: str, _body: EmptyBody, state: LabelerDep) -> JSONResponse:
    name, path = state.resolve(name)
    changed = fill_recording(state.store, name, state.shape(path).frame_count)
    return uncached_json({"frames_changed": changed})


@router.post("/api/recordings/{name:path}/verify")
def verify(name: str, body: VerifyRangeBody, state: LabelerDep) -> JSONResponse:
    name, path = state.resolve(name)
    frame_count = state.shape(path).frame_count
    if not 0 <= body.first <= body.last < frame_count:
        raise HTTPException(422, f"range {body.first}..{body.last} not in 0..{frame_count - 1}")
    frames = range(body.first, body.last + 1)
    changed = verify_in_store(state.store, name, frame_count, frames)
    return uncached_json({"frames_changed": changed})


@router.post("/api/recordings/{name:path}/preannotate")
def preannotate(name: str, _body: EmptyBody, state: LabelerDep) -> JSONResponse:
    name, path = state.resolve(name)
    state.shape(path)  # 422 for a file that does not read
    truth = state.frame_source.read(path, ground_truth_boxes)
    changed = preannotate_in_store(state.store, name, truth)
    return uncached_json({"frames_changed": changed})


@router.get("/api/classes")
def classes(state: LabelerDep) -> JSONResponse:
    return uncached_json({"classes": state.store.classes()})


@router.put("/api/classes")
def set_classes(body: ClassesBody, state: LabelerDep) -> JSONResponse:
    problems = [p for p in map(class_name_problem, body.classes) if p is not None]
    if problems or len(set(body.classes)) != len(body.classes) or not body.classes:
        raise HTTPException(422, "; ".join(problems) or "classes must be non-empty, unique")
    state.store.set_classes(body.classes)
    return uncached_json({"classes": state.store.classes()})
