"""Recording names: paths relative to the recordings folder that must resolve inside it.

A recording's name in the annotation database and in the web API is its resolved path
relative to the recordings folder, with POSIX separators (`ep0001.mcap`). Anything that
leaves the folder (`..`, absolute paths, links to files outside) is refused.

Exported frames are files named after their recording and index (`ep0001_000012.jpg`).
The recording's path is encoded reversibly: `%` becomes `%25`, `/` becomes `%2F`, and an
underscore after another `%5F`, so `sub/my__ep.mcap` exports as `sub%2Fmy_%5Fep_000012.jpg`
and every exported name reads back as exactly one recording. Older exports wrote `/` as
`__`; a name with `__` is one of those, and reads as the recording it names when only one
of its two readings (`__` kept, `__` as `/`) names a recording.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from collector.recording import contract

# frame indices of up to 18 digits: every index a recording can hold, and an int64 in SQLite
_FRAME_IMAGE_NAME = re.compile(
    r"(?P<stem>.+)_(?P<index>\d{6,18})\.(?:jpg|jpeg|png)", re.IGNORECASE | re.DOTALL
)
_ESCAPES = {"%": "%25", "/": "%2F", "_": "%5F"}
_ESCAPED = re.compile("|".join(_ESCAPES.values()))
_UNESCAPED = {escape: character for character, escape in _ESCAPES.items()}
_ENCODED_STEM = re.compile(r"(?:[^%_]|_(?!_)|%25|%2F|%5F)*")  # what frame_image_name writes
_LEGACY_SEPARATOR = "__"  # what exports wrote for `/` before the reversible encoding


class RecordingPathError(ValueError):
    """A recording name or path that does not name a recording inside the folder; `reason`
    says why without the name."""

    def __init__(self, name: str, reason: str) -> None:
        super().__init__(f"{name!r}: {reason}")
        self.reason = reason


def recording_id(recordings_folder: Path, recording_path: Path) -> str:
    """The database name of `recording_path` (absolute, or relative to the working
    directory): its resolved path relative to the resolved recordings folder."""
    root = Path(recordings_folder).resolve()
    resolved = Path(recording_path).resolve()
    if not resolved.is_relative_to(root):
        raise RecordingPathError(str(recording_path), f"not inside the recordings folder {root}")
    return resolved.relative_to(root).as_posix()


def resolve_recording_name(recordings_folder: Path, name: str) -> Path:
    """The file a recording name (as the web API receives it) names inside the folder;
    RecordingPathError for anything else: a name that leaves the folder, a link to a file
    outside it or to nothing, a directory, a name the file system refuses."""
    if "\x00" in name or "\\" in name or not name:
        raise RecordingPathError(name, "not a recording name")
    if not name.isprintable():
        raise RecordingPathError(name, "not a recording name (unprintable characters)")
    pure = PurePosixPath(name)
    if pure.is_absolute() or any(part in ("..", ".", "") for part in name.split("/")):
        raise RecordingPathError(name, "recording names are paths inside the folder")
    if not name.endswith(contract.RECORDING_SUFFIX):
        raise RecordingPathError(name, f"not a recording file (*{contract.RECORDING_SUFFIX})")
    root = Path(recordings_folder).resolve()
    try:
        resolved = (root / pure).resolve()
        if not resolved.is_relative_to(root):
            raise RecordingPathError(name, "a link to a file outside the recordings folder")
        if resolved.is_file():
            return resolved
        if (root / pure).is_symlink() and not resolved.exists():
            raise RecordingPathError(name, "a link to a file that does not exist")
        if resolved.exists():
            raise RecordingPathError(name, "not a file")
    except OSError as error:  # a name too long for the file system
        raise RecordingPathError(name, error.strerror or type(error).__name__) from error
    except RuntimeError as error:  # pathlib's word for a link loop
        raise RecordingPathError(name, "a link loop") from error
    raise RecordingPathError(name, "no such recording")


def frame_image_name(recording: str, frame_index: int) -> str:
    """The file name of an exported frame: `ep0001_000012.jpg`, the recording's path
    without its suffix, encoded so that `parse_frame_image_name` reads it back."""
    stem = recording.removesuffix(contract.RECORDING_SUFFIX)
    stem = stem.replace("%", _ESCAPES["%"]).replace("/", _ESCAPES["/"])
    stem = re.sub(r"(?<=_)_", _ESCAPES["_"], stem)
    return f"{stem}_{frame_index:06d}.jpg"


@dataclass(frozen=True)
class FrameImageName:
    """What an exported frame's file name says: the recording names it can be read as (one
    for a name `frame_image_name` writes, two for an older export's name with `__`) and the
    frame index."""

    recordings: tuple[str, ...]
    frame_index: int


def parse_frame_image_name(file_name: str) -> FrameImageName | None:
    """The readings of an exported frame's file name, or None for another name."""
    match = _FRAME_IMAGE_NAME.fullmatch(file_name)
    if match is None:
        return None
    stem = match["stem"]
    if _ENCODED_STEM.fullmatch(stem):
        readings = [_ESCAPED.sub(lambda escape: _UNESCAPED[escape[0]], stem)]
    else:
        readings = list(dict.fromkeys([stem, stem.replace(_LEGACY_SEPARATOR, "/")]))
    return FrameImageName(
        tuple(reading + contract.RECORDING_SUFFIX for reading in readings), int(match["index"])
    )


def resolve_frame_image_name(recordings_folder: Path, image: FrameImageName) -> Path:
    """The recording an exported frame's name reads as: the one reading that names a
    recording in the folder. RecordingPathError when none does or more than one does."""
    found: dict[str, Path] = {}
    errors: list[RecordingPathError] = []
    for name in image.recordings:
        try:
            found[name] = resolve_recording_name(recordings_folder, name)
        except RecordingPathError as error:
            errors.append(error)
    if len(found) > 1:
        names = " and ".join(repr(name) for name in found)
        raise RecordingPathError(image.recordings[0], f"ambiguous: names both {names}")
    if not found:
        raise errors[0]
    return next(iter(found.values()))
