"""The recordings of the folder: the listing with each one's labeling progress, recovery of
a damaged file, and one recording's size and saved annotations."""

from __future__ import annotations

from dataclasses import asdict

from fastapi import APIRouter, HTTPException
from fastapi.responses import JSONResponse

from collector.recording.recovery import recover_damaged
from collector.recording.types import RecordingError
from labeler.api_models import RecoverBody
from labeler.recording_listing import list_folder
from labeler.routes.responses import uncached_json
from labeler.routes.state import LabelerDep

router = APIRouter()


@router.get("/api/recordings")
def recordings(state: LabelerDep) -> JSONResponse:
    """Every `*.mcap` entry of the folder; one the labeler cannot read has its `problem`."""
    rows = []
    for entry in list_folder(state.recordings_folder):
        listing = entry.listing
        progress = state.store.progress(entry.recording or entry.name)
        rows.append(
            {
                "name": entry.name,
                "bowl": None if listing is None else listing.bowl,
                "food": None if listing is None else listing.food,
                "position": None if listing is None else listing.position,
                "frame_count": 0 if listing is None else listing.frame_count,
                "duration_s": 0.0 if listing is None else listing.duration_s,
                "score": None
                if listing is None or listing.outcome is None
                else listing.outcome.effective_score,
                "problem": entry.problem,
                "recovery": None if listing is None else listing.recovery_note,
                "recoverable": entry.recoverable,
                "file_version": entry.file_version,
                "progress": asdict(progress),
            }
        )
    return uncached_json({"recordings": rows})


@router.post("/api/recover")
def recover(body: RecoverBody, state: LabelerDep) -> JSONResponse:
    _name, path = state.resolve(body.name)
    try:
        result = recover_damaged(path)
    except RecordingError as error:
        raise HTTPException(422, error.problem) from error
    recovered = result.recording_path
    return uncached_json(
        {
            "name": recovered.relative_to(state.recordings_folder).as_posix()
            if recovered
            else None,
            "frames_recovered": result.frames_recovered,
        }
    )


@router.get("/api/recordings/{name:path}/annotations")
def annotations(name: str, state: LabelerDep) -> JSONResponse:
    name, path = state.resolve(name)
    shape = state.shape(path)
    saved = state.store.frames(name)
    return uncached_json(
        {
            "name": name,
            "frame_count": shape.frame_count,
            "width_px": shape.width_px,
            "height_px": shape.height_px,
            "classes": state.store.classes(),
            "preannotate_on_open": state.config.preannotate_on_open,
            "frames": {str(i): a.to_dict() for i, a in saved.items()},
        }
    )
