"""The recordings of a folder: list them with their conditions, outcome and soundness, delete one.

Listing a folder never fails for one entry. A `*.mcap` entry that is a link to nothing or out
of the folder, a folder or another non-file, a name the file system refuses or one that is
not UTF-8, a file that does not open, and a file with a chunk that fails its CRC check
(`Recording.check_chunks`, which reads the whole file) is listed with its problem; the others
as usual, a recovered one with what its recovery lost.
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path

from collector.recording import contract
from collector.recording.metadata import RecoveryInfo
from collector.recording.reader import open_recording
from collector.recording.types import Outcome, RecordingError


@dataclass(frozen=True)
class RecordingListing:
    """One line of a folder listing; `problem` is set for files that cannot be read or are
    damaged (a damaged file that opens keeps its conditions and counts)."""

    path: Path
    bowl: str | None
    food: str | None
    position: str | None
    frame_count: int
    duration_s: float
    end_status: str | None  # None when recovered from a partial file, partial or unreadable
    outcome: Outcome | None
    recovery: RecoveryInfo | None  # set for a file rebuilt by recovery
    problem: str | None

    @property
    def recovery_note(self) -> str | None:
        """`recovered, 7 frames lost (140-146)` for a recovered file; None otherwise."""
        return None if self.recovery is None else self.recovery.describe()


def list_recordings(folder: Path) -> list[RecordingListing]:
    """Every `*.mcap` entry of `folder`, by name; partial, damaged and unreadable ones are
    listed with their problem. Only a folder that cannot be listed raises (an OSError)."""
    if not folder.is_dir():
        raise NotADirectoryError(f"{folder}: not a folder")
    root = Path(os.path.realpath(folder))
    with os.scandir(folder) as entries:
        names = sorted(
            entry.name for entry in entries if entry.name.endswith(contract.RECORDING_SUFFIX)
        )
    return [_listing(folder / name, root) for name in names]


def delete_recording(path: Path) -> None:
    """Delete one recording or partial file; anything else is refused."""
    if path.suffix != contract.RECORDING_SUFFIX or not path.is_file():
        raise ValueError(f"{path}: not a recording file (*{contract.RECORDING_SUFFIX})")
    path.unlink()


def _listing(path: Path, root: Path) -> RecordingListing:
    problem = _entry_problem(path, root)
    if problem is not None:
        return _unreadable(path, problem)
    if contract.is_partial(path):
        return _unreadable(path, "partial: not closed cleanly (run `avil-recordings recover`)")
    try:
        with open_recording(path) as recording:
            chunks = recording.check_chunks()
            scene = recording.scene_config
            metadata = recording.metadata
            return RecordingListing(
                path=path,
                bowl=scene.get(contract.SCENE_KEY_BOWL),
                food=scene.get(contract.SCENE_KEY_FOOD),
                position=scene.get(contract.SCENE_KEY_POSITION),
                frame_count=len(recording),
                duration_s=recording.duration_s,
                end_status=metadata.end_status,
                outcome=metadata.outcome,
                recovery=metadata.recovery,
                problem=None
                if chunks.ok
                else f"{chunks.describe()} (run `avil-recordings recover {path.name}`)",
            )
    except RecordingError as error:
        return _unreadable(path, error.problem)
    except OSError as error:
        return _unreadable(path, f"cannot be read: {error.strerror or error}")


def _entry_problem(path: Path, root: Path) -> str | None:
    """Why the entry `path` is not a recording file to open, or None."""
    try:
        path.name.encode()
    except UnicodeEncodeError:
        return "the file name is not UTF-8"
    try:
        is_link = stat.S_ISLNK(path.lstat().st_mode)
        mode = path.stat().st_mode
    except FileNotFoundError:
        return "a link to nothing" if path.is_symlink() else "gone while the folder was listed"
    except OSError as error:
        return f"cannot be read: {error.strerror or error}"
    if is_link and not Path(os.path.realpath(path)).is_relative_to(root):
        return "a link to a file outside the folder"
    if stat.S_ISDIR(mode):
        return "a folder, not a recording file"
    if not stat.S_ISREG(mode):
        return "not a regular file"
    return None


def _unreadable(path: Path, problem: str) -> RecordingListing:
    return RecordingListing(path, None, None, None, 0, 0.0, None, None, None, problem)
