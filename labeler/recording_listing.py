"""The labeler's list of its recordings folder: every `*.mcap` entry, readable or not.

The catalog (`collector.recording.catalog.list_recordings`) reads each file of the folder.
Before its word is taken, each entry must be a file the labeler serves
(`resolve_recording_name`): a link to a file outside the folder or to nothing, a link loop,
a directory, a name that is not UTF-8 are listed as unreadable with the reason, and nothing
is read from them. One bad entry never keeps the others from the list.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from collector.recording import contract
from collector.recording.catalog import RecordingListing, list_recordings
from collector.recording.recovery import looks_recoverable
from labeler.recording_paths import RecordingPathError, recording_id, resolve_recording_name


@dataclass(frozen=True)
class ListedRecording:
    """One entry of the folder. `listing` is the catalog's, None for an entry the labeler
    does not serve; `problem` says why the entry cannot be labeled, if so."""

    name: str  # the entry's name, as the API takes it
    recording: str | None  # its name in the label store (a link's target), None if unserved
    listing: RecordingListing | None
    problem: str | None
    recoverable: bool
    file_version: str  # changes whenever the file does (its modification time in ns)


def list_folder(folder: Path) -> list[ListedRecording]:
    """Every `*.mcap` entry of the resolved recordings folder, by name."""
    entries = sorted(folder.glob(f"*{contract.RECORDING_SUFFIX}"))
    problems = {entry.name: _entry_problem(folder, entry) for entry in entries}
    catalog: dict[str, RecordingListing] = {}
    if any(problem is None for problem in problems.values()):
        catalog = {listing.path.name: listing for listing in list_recordings(folder)}
    return [_listed(folder, entry, problems[entry.name], catalog) for entry in entries]


def _entry_problem(folder: Path, entry: Path) -> str | None:
    """Why the labeler does not serve this entry of the folder, or None when it does."""
    if not _is_utf8(entry.name):
        return "the file name is not UTF-8"
    try:
        resolve_recording_name(folder, entry.name)
    except RecordingPathError as error:
        return error.reason
    return None


def _listed(
    folder: Path, entry: Path, problem: str | None, catalog: dict[str, RecordingListing]
) -> ListedRecording:
    name = _display_name(entry.name)
    listing = catalog.get(entry.name) if problem is None else None
    if problem is None and listing is None:
        problem = "not listed by the catalog"
    if listing is None:
        return ListedRecording(name, None, None, problem, False, "")
    try:
        file_version = str(entry.stat().st_mtime_ns)
    except OSError as error:  # gone since it was listed
        return ListedRecording(name, None, None, error.strerror, False, "")
    return ListedRecording(
        name=name,
        recording=recording_id(folder, entry),
        listing=listing,
        problem=listing.problem,
        recoverable=listing.problem is not None and looks_recoverable(entry),
        file_version=file_version,
    )


def _is_utf8(file_name: str) -> bool:
    try:
        file_name.encode("utf-8")
    except UnicodeEncodeError:  # undecodable bytes, kept as surrogates by os.fsdecode
        return False
    return True


def _display_name(file_name: str) -> str:
    """The entry's name as text JSON carries: undecodable bytes become U+FFFD."""
    return os.fsencode(file_name).decode("utf-8", "replace")
