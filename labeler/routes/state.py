"""`LabelerState`: what every route of one app works on, kept on `app.state.labeler` and
handed to a route by the dependency `LabelerDep`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

from fastapi import Depends, HTTPException, Request

from collector.recording.types import RecordingError
from labeler.config import LabelerConfig
from labeler.frame_source import FrameSource
from labeler.label_store import LabelStore
from labeler.recording_paths import RecordingPathError, recording_id, resolve_recording_name


@dataclass(frozen=True)
class RecordingShape:
    frame_count: int
    width_px: int
    height_px: int


@dataclass(frozen=True)
class LabelerState:
    config: LabelerConfig
    recordings_folder: Path  # resolved: names are paths relative to it
    store: LabelStore
    frame_source: FrameSource

    def resolve(self, name: str) -> tuple[str, Path]:
        """(database name, file) of a recording name from a URL, 404 for a name that leaves
        the folder or names no file; a link inside the folder gets the name of its target."""
        try:
            path = resolve_recording_name(self.recordings_folder, name)
        except RecordingPathError as error:
            raise HTTPException(404, str(error)) from error
        return recording_id(self.recordings_folder, path), path

    def shape(self, path: Path) -> RecordingShape:
        """The frame count and image size of a recording; 422 for a file that does not read,
        404 for one gone since it was resolved."""
        try:
            return self.frame_source.read(
                path, lambda r: RecordingShape(len(r), r.camera.width_px, r.camera.height_px)
            )
        except RecordingError as error:
            raise HTTPException(422, error.problem) from error
        except FileNotFoundError as error:
            raise HTTPException(404, f"{path.name}: no such recording") from error

    def frame_shape(self, name: str, path: Path, index: int) -> RecordingShape:
        """`shape(path)`, and 404 when the recording has no frame `index` (negative ones
        included: an index counts from the first frame only)."""
        shape = self.shape(path)
        if not 0 <= index < shape.frame_count:
            raise HTTPException(404, f"{name} has no frame {index}")
        return shape


def labeler_state(request: Request) -> LabelerState:
    return request.app.state.labeler


LabelerDep = Annotated[LabelerState, Depends(labeler_state)]
