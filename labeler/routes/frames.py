"""A recording's frames as images: the recorded JPEG, and the mask of its saved boxes."""

from __future__ import annotations

import cv2
from fastapi import APIRouter, HTTPException
from fastapi.responses import Response

from collector.recording.types import RecordingError
from labeler.masks import box_mask
from labeler.routes.responses import NO_STORE
from labeler.routes.state import LabelerDep

router = APIRouter()

# the page asks for frames with the file's modification time in the URL
_FRAME_CACHE = {"Cache-Control": "private, max-age=86400"}


@router.get("/api/recordings/{name:path}/frames/{index}.jpg")
def frame_jpeg(name: str, index: int, state: LabelerDep) -> Response:
    name, path = state.resolve(name)
    state.frame_shape(name, path, index)
    try:
        jpeg = state.frame_source.frame_jpeg(path, index)
    except RecordingError as error:
        raise HTTPException(422, error.problem) from error
    return Response(jpeg, media_type="image/jpeg", headers=_FRAME_CACHE)


@router.get("/api/recordings/{name:path}/frames/{index}/mask.png")
def frame_mask(name: str, index: int, state: LabelerDep) -> Response:
    """255 inside the frame's saved boxes (every class), 0 elsewhere."""
    name, path = state.resolve(name)
    shape = state.frame_shape(name, path, index)
    boxes = [labeled.box for labeled in state.store.get(name, index).boxes]
    _ok, png = cv2.imencode(".png", box_mask(boxes, shape.width_px, shape.height_px) * 255)
    return Response(png.tobytes(), media_type="image/png", headers=NO_STORE)
