"""The labeler's web app: `create_app(config)` returns the FastAPI application.

Every API route lives under `/api`; the page is `/` and its files `/static/<name>`. Frames
are read straight from the MCAP files by index; labels live in the SQLite store.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import asdict
from pathlib import Path

import cv2
from fastapi import FastAPI, HTTPException, Request
from fastapi.responses import JSONResponse, Response

from collector.recording.catalog import list_recordings
from collector.recording.recovery import looks_recoverable, recover_damaged
from collector.recording.types import RecordingError
from labeler.annotation import class_name_problem
from labeler.api_models import (
    ClassesBody,
    EmptyBody,
    ExportBody,
    FrameSaveBody,
    ImportVocBody,
    RecoverBody,
    VerifyRangeBody,
)
from labeler.config import LabelerConfig
from labeler.export import export_labels
from labeler.fill import fill_recording
from labeler.frame_source import FrameSource
from labeler.label_store import VersionConflict
from labeler.masks import box_mask
from labeler.preannotate import ground_truth_boxes, preannotate_in_store, verify_in_store
from labeler.recording_paths import RecordingPathError, recording_id, resolve_recording_name
from labeler.security import SecurityMiddleware
from labeler.sqlite_store import SqliteLabelStore
from labeler.voc_import import VocDocument, import_voc
from labeler.web_files import page_routes

_NO_STORE = {"Cache-Control": "no-store"}


def create_app(config: LabelerConfig) -> FastAPI:
    """The app over `config.recordings_folder`; the store and open files close at shutdown."""
    folder = config.recordings_folder.resolve()
    store = SqliteLabelStore(config.database)
    frames = FrameSource()

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        yield
        frames.close()
        store.close()

    app = FastAPI(
        title="avil labeler", lifespan=lifespan, docs_url=None, redoc_url=None, openapi_url=None
    )
    app.add_middleware(
        SecurityMiddleware,
        allowed_hosts=config.allowed_hosts,
        token=config.token,
        max_body_bytes=config.max_body_bytes,
    )
    app.include_router(page_routes())

    def resolve(name: str) -> tuple[str, Path]:
        """(database name, file) of a recording name from a URL; a link inside the folder
        gets the name of the file it links to."""
        try:
            path = resolve_recording_name(folder, name)
        except RecordingPathError as error:
            raise HTTPException(404, str(error)) from error
        return recording_id(folder, path), path

    def shape(path: Path) -> tuple[int, int, int]:
        """(frame count, width, height) of a recording."""
        try:
            return frames.read(path, lambda r: (len(r), r.camera.width_px, r.camera.height_px))
        except RecordingError as error:
            raise HTTPException(422, error.problem) from error

    @app.exception_handler(VersionConflict)
    async def conflict(_request: Request, error: VersionConflict) -> JSONResponse:
        return JSONResponse(
            {"detail": str(error), "current": error.current.to_dict()}, 409, _NO_STORE
        )

    @app.get("/api/recordings")
    def recordings() -> JSONResponse:
        listing = []
        for entry in list_recordings(folder):
            name = entry.path.relative_to(folder).as_posix()
            progress = store.progress(recording_id(folder, entry.path))
            listing.append(
                {
                    "name": name,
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
        return JSONResponse({"recordings": listing}, headers=_NO_STORE)

    @app.post("/api/recover")
    def recover(body: RecoverBody) -> JSONResponse:
        _name, path = resolve(body.name)
        try:
            result = recover_damaged(path)
        except RecordingError as error:
            raise HTTPException(422, error.problem) from error
        recovered = result.recording_path
        return JSONResponse(
            {
                "name": recovered.relative_to(folder).as_posix() if recovered else None,
                "frames_recovered": result.frames_recovered,
            },
            headers=_NO_STORE,
        )

    @app.get("/api/recordings/{name:path}/annotations")
    def annotations(name: str) -> JSONResponse:
        name, path = resolve(name)
        frame_count, width_px, height_px = shape(path)
        saved = store.frames(name)
        return JSONResponse(
            {
                "name": name,
                "frame_count": frame_count,
                "width_px": width_px,
                "height_px": height_px,
                "classes": store.classes(),
                "preannotate_on_open": config.preannotate_on_open,
                "frames": {str(i): a.to_dict() for i, a in saved.items()},
            },
            headers=_NO_STORE,
        )

    @app.get("/api/recordings/{name:path}/frames/{index}.jpg")
    def frame_jpeg(name: str, index: int) -> Response:
        _name, path = resolve(name)
        try:
            jpeg = frames.frame_jpeg(path, index)
        except IndexError as error:
            raise HTTPException(404, str(error)) from error
        except RecordingError as error:
            raise HTTPException(422, error.problem) from error
        # the page asks for frames with the file's modification time in the URL
        cache = {"Cache-Control": "private, max-age=86400"}
        return Response(jpeg, media_type="image/jpeg", headers=cache)

    @app.get("/api/recordings/{name:path}/frames/{index}/mask.png")
    def frame_mask(name: str, index: int) -> Response:
        name, path = resolve(name)
        frame_count, width_px, height_px = shape(path)
        if not 0 <= index < frame_count:
            raise HTTPException(404, f"{name} has no frame {index}")
        boxes = [labeled.box for labeled in store.get(name, index).boxes]
        _ok, png = cv2.imencode(".png", box_mask(boxes, width_px, height_px) * 255)
        return Response(png.tobytes(), media_type="image/png", headers=_NO_STORE)

    @app.put("/api/recordings/{name:path}/frames/{index}")
    def save_frame(name: str, index: int, body: FrameSaveBody) -> JSONResponse:
        name, path = resolve(name)
        frame_count, width_px, height_px = shape(path)
        if not 0 <= index < frame_count:
            raise HTTPException(404, f"{name} has no frame {index}")
        problems = body.problems(width_px, height_px, store.classes())
        if problems:
            raise HTTPException(422, "; ".join(problems))
        saved = store.save(
            name,
            index,
            body.labeled_boxes(),
            verified=body.verified,
            base_version=body.base_version,
        )
        return JSONResponse(saved.to_dict(), headers=_NO_STORE)

    @app.post("/api/recordings/{name:path}/fill")
    def fill(name: str, _body: EmptyBody) -> JSONResponse:
        name, path = resolve(name)
        frame_count, _w, _h = shape(path)
        changed = fill_recording(store, name, frame_count)
        return JSONResponse({"frames_changed": changed}, headers=_NO_STORE)

    @app.post("/api/recordings/{name:path}/verify")
    def verify(name: str, body: VerifyRangeBody) -> JSONResponse:
        name, path = resolve(name)
        frame_count, _w, _h = shape(path)
        if not 0 <= body.first <= body.last < frame_count:
            raise HTTPException(422, f"range {body.first}..{body.last} not in 0..{frame_count - 1}")
        changed = verify_in_store(store, name, frame_count, range(body.first, body.last + 1))
        return JSONResponse({"frames_changed": changed}, headers=_NO_STORE)

    @app.post("/api/recordings/{name:path}/preannotate")
    def preannotate(name: str, _body: EmptyBody) -> JSONResponse:
        name, path = resolve(name)
        shape(path)
        truth = frames.read(path, ground_truth_boxes)
        changed = preannotate_in_store(store, name, truth)
        return JSONResponse({"frames_changed": changed}, headers=_NO_STORE)

    @app.get("/api/classes")
    def classes() -> JSONResponse:
        return JSONResponse({"classes": store.classes()}, headers=_NO_STORE)

    @app.put("/api/classes")
    def set_classes(body: ClassesBody) -> JSONResponse:
        problems = [p for p in map(class_name_problem, body.classes) if p is not None]
        if problems or len(set(body.classes)) != len(body.classes) or not body.classes:
            raise HTTPException(422, "; ".join(problems) or "classes must be non-empty, unique")
        store.set_classes(body.classes)
        return JSONResponse({"classes": store.classes()}, headers=_NO_STORE)

    @app.post("/api/export")
    def export(body: ExportBody) -> JSONResponse:
        result = export_labels(
            folder, store, frames, body.format, config.exports, verified_only=body.verified_only
        )
        return JSONResponse(
            {
                "folder": str(result.folder),
                "frame_count": result.frame_count,
                "box_count": result.box_count,
            },
            headers=_NO_STORE,
        )

    @app.post("/api/import/voc")
    def import_voc_files(body: ImportVocBody) -> JSONResponse:
        documents = [VocDocument(d.name, d.xml) for d in body.documents]
        report = import_voc(folder, store, frames, documents)
        status = 200 if not report.problems else 422
        return JSONResponse(
            {"imported_frames": report.imported_frames, "problems": list(report.problems)},
            status,
            _NO_STORE,
        )

    return app
