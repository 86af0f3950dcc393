"""The recordings of a folder: list them with their conditions and outcome, delete one."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from collector.recording import contract
from collector.recording.reader import open_recording
from collector.recording.types import Outcome, RecordingError


@dataclass(frozen=True)
class RecordingListing:
    """One line of a folder listing; `problem` is set for files that cannot be read."""

    path: Path
    bowl: str | None
    food: str | None
    position: str | None
    frame_count: int
    duration_s: float
    end_status: str | None  # None when recovered, partial or unreadable
    outcome: Outcome | None
    recovered: bool
    problem: str | None


def list_recordings(folder: Path) -> list[RecordingListing]:
    """Every `*.mcap` file in `folder`, by name; partial and unreadable files are listed with
    their problem."""
    if not folder.is_dir():
        raise NotADirectoryError(f"{folder}: not a folder")
    return [_listing(path) for path in sorted(folder.glob(f"*{contract.RECORDING_SUFFIX}"))]


def delete_recording(path: Path) -> None:
    """Delete one recording or partial file; anything else is refused."""
    if path.suffix != contract.RECORDING_SUFFIX or not path.is_file():
        raise ValueError(f"{path}: not a recording file (*{contract.RECORDING_SUFFIX})")
    path.unlink()


def _listing(path: Path) -> RecordingListing:
    if contract.is_partial(path):
        return _unreadable(path, "partial: not closed cleanly (run `avil-recordings recover`)")
    try:
        with open_recording(path) as recording:
            scene = recording.scene_config
            return RecordingListing(
                path=path,
                bowl=scene.get(contract.SCENE_KEY_BOWL),
                food=scene.get(contract.SCENE_KEY_FOOD),
                position=scene.get(contract.SCENE_KEY_POSITION),
                frame_count=len(recording),
                duration_s=recording.duration_s,
                end_status=recording.metadata.end_status,
                outcome=recording.metadata.outcome,
                recovered=recording.metadata.recovered,
                problem=None,
            )
    except RecordingError as error:
        return _unreadable(path, error.problem)


def _unreadable(path: Path, problem: str) -> RecordingListing:
    return RecordingListing(path, None, None, None, 0, 0.0, None, None, False, problem)
