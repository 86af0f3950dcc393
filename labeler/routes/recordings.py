"""The recordings of the folder: the listing with each one's labeling progress, recovery of
a damaged file, and one recording's size and saved annotations."""

from __future__ import annotations

from dataclasses import asdict

from fastapi import APIRouter, HTTPException
from fastapi.responses import JSONResponse

from collector.recording.catalog import list_recordings
from collector.recording.recovery import looks_recoverable, recover_damaged
from collector.recording.types import RecordingError
from labeler.api_models import RecoverBody
from labeler.recording_paths import recording_id
from labeler.routes.responses import uncached_json
from labeler.routes.state import LabelerDep

router = APIRouter()


@router.get("/api/recordings")
def recordings(state: LabelerDep) -> JSONResponse:
    folder = state.recordings_folder
    listing = []
    for entry in list_recordings(folder):
        progress = state.store.progress(recording_id(folder, entry.path))
        listing.append(
            {
                "name": entry.path.relative_to(folder).as_posix(),
                "bowl": entry.bowl,
                "food": entry.food,
                "position": entry.position,
                "frame_count": entry.frame_count,
                "duration_s": entry.duration_s,
                "score": None if entry.outcome is None else entry.outcome.effective_score,
                "problem": entry.problem,
                "recoverable": entry.problem is not None and looks_recoverable(entry.path),
                "file_version": f"{entry.path.stat().st_mtime_ns}",
                "progress": asdict(progress),
            }
        )
    return uncached_json({"recordings": listing})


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
