"""Recording names: paths relative to the recordings folder that must resolve inside it.

A recording's name in the annotation database and in the web API is its resolved path
relative to the recordings folder, with POSIX separators (`ep0001.mcap`). Anything that
leaves the folder (`..`, absolute paths, links to files outside) is refused.
"""

from __future__ import annotations

import re
from pathlib import Path, PurePosixPath

from collector.recording import contract

_FRAME_IMAGE_NAME = re.compile(r"(?P<stem>.+)_(?P<index>\d{6,})\.(?:jpg|jpeg|png)", re.IGNORECASE)


class RecordingPathError(ValueError):
    """A recording name or path that does not name a recording inside the folder."""


def recording_id(recordings_folder: Path, recording_path: Path) -> str:
    """The database name of `recording_path` (absolute, or relative to the working
    directory): its resolved path relative to the resolved recordings folder."""
    root = Path(recordings_folder).resolve()
    resolved = Path(recording_path).resolve()
    if not resolved.is_relative_to(root):
        raise RecordingPathError(f"{recording_path}: not inside the recordings folder {root}")
    return resolved.relative_to(root).as_posix()


def resolve_recording_name(recordings_folder: Path, name: str) -> Path:
    """The file a recording name (as the web API receives it) names inside the folder;
    RecordingPathError for anything else, including a missing file."""
    if "\x00" in name or "\\" in name or not name:
        raise RecordingPathError(f"{name!r}: not a recording name")
    pure = PurePosixPath(name)
    if pure.is_absolute() or any(part in ("..", ".", "") for part in name.split("/")):
        raise RecordingPathError(f"{name!r}: recording names are paths inside the folder")
    if not name.endswith(contract.RECORDING_SUFFIX):
        raise RecordingPathError(f"{name!r}: not a recording file (*{contract.RECORDING_SUFFIX})")
    root = Path(recordings_folder).resolve()
    resolved = (root / pure).resolve()
    if not resolved.is_relative_to(root):
        raise RecordingPathError(f"{name!r}: resolves outside the recordings folder")
    if not resolved.is_file():
        raise RecordingPathError(f"{name!r}: no such recording")
    return resolved


def frame_image_name(recording: str, frame_index: int) -> str:
    """The file name of an exported frame: `ep0001_000012.jpg` (`/` in names becomes `__`)."""
    stem = recording.removesuffix(contract.RECORDING_SUFFIX).replace("/", "__")
    return f"{stem}_{frame_index:06d}.jpg"


def parse_frame_image_name(file_name: str) -> tuple[str, int] | None:
    """(recording name, frame index) of an exported frame's file name, or None."""
    match = _FRAME_IMAGE_NAME.fullmatch(file_name)
    if match is None:
        return None
    recording = match["stem"].replace("__", "/") + contract.RECORDING_SUFFIX
    return recording, int(match["index"])
