"""`AnnotationStore`: frame annotations in one SQLite file (WAL) beside the recordings.

    store = AnnotationStore(default_db_path(Path("recordings")))
    current = store.get("ep0001.mcap", 12)
    store.save("ep0001.mcap", 12, boxes, verified=True, base_version=current.version)

Recordings are named by their path relative to the recordings folder; the MCAP files are
never written. Every frame's annotation carries a version that each save increments; a save
based on a stale version raises `VersionConflict` and changes nothing. Each save is one
transaction, committed with `synchronous=FULL` before it returns, so an acknowledged save
survives the process being killed.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from pathlib import Path

from labeler.annotation import DEFAULT_CLASS, BoxSource, FrameAnnotation, LabeledBox

DB_FILE_NAME = "avil_labels.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS frames (
    recording TEXT NOT NULL,
    frame_index INTEGER NOT NULL,
    boxes_json TEXT NOT NULL,
    verified INTEGER NOT NULL,
    version INTEGER NOT NULL,
    updated_utc TEXT NOT NULL,
    PRIMARY KEY (recording, frame_index)
);
CREATE TABLE IF NOT EXISTS classes (
    position INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE
);
"""

FrameUpdate = Callable[[FrameAnnotation], FrameAnnotation | None]
"""Given a frame's current annotation, its new one, or None to leave it as it is."""


class VersionConflict(Exception):
    """A save based on a version that is no longer the stored one."""

    def __init__(self, current: FrameAnnotation) -> None:
        super().__init__(
            f"{current.recording} frame {current.frame_index} is at version {current.version}"
        )
        self.current = current


@dataclass(frozen=True)
class LabelingProgress:
    """How far one recording's labeling has come, in frames."""

    annotated: int  # frames with at least one box
    verified: int
    pre_annotated: int  # frames with at least one pre-annotated box


def default_db_path(recordings_folder: Path) -> Path:
    """The annotation database of a recordings folder: a file inside it."""
    return Path(recordings_folder) / DB_FILE_NAME


class AnnotationStore:
    """One connection shared by the server's threads, serialized by a lock."""

    def __init__(self, db_path: Path) -> None:
        self.db_path = Path(db_path)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(self.db_path, isolation_level=None, check_same_thread=False)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute("PRAGMA busy_timeout=5000")
        self._db.executescript(_SCHEMA)

    def close(self) -> None:
        with self._lock:
            self._db.close()

    def __enter__(self) -> AnnotationStore:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def get(self, recording: str, frame_index: int) -> FrameAnnotation:
        """The frame's annotation; an empty one at version 0 when it was never saved."""
        with self._lock:
            return self._read(recording, frame_index)

    def frames(self, recording: str) -> dict[int, FrameAnnotation]:
        """Every saved frame of one recording, by frame index."""
        with self._lock:
            rows = self._db.execute(
                "SELECT frame_index, boxes_json, verified, version, updated_utc FROM frames "
                "WHERE recording = ? ORDER BY frame_index",
                (recording,),
            ).fetchall()
        return {row[0]: _annotation(recording, *row) for row in rows}

    def recordings(self) -> list[str]:
        with self._lock:
            rows = self._db.execute("SELECT DISTINCT recording FROM frames ORDER BY 1").fetchall()
        return [row[0] for row in rows]

    def progress(self, recording: str) -> LabelingProgress:
        annotations = self.frames(recording).values()
        return LabelingProgress(
            annotated=sum(1 for a in annotations if a.boxes),
            verified=sum(1 for a in annotations if a.verified),
            pre_annotated=sum(
                1 for a in annotations if any(b.source is BoxSource.PRE for b in a.boxes)
            ),
        )

    def save(
        self,
        recording: str,
        frame_index: int,
        boxes: Sequence[LabeledBox],
        *,
        verified: bool,
        base_version: int,
    ) -> FrameAnnotation:
        """Replace the frame's boxes and verified flag; `base_version` is the version the
        change was made on. Raises VersionConflict when that is not the stored version."""

        def update(current: FrameAnnotation) -> FrameAnnotation:
            if current.version != base_version:
                raise VersionConflict(current)
            return replace(current, boxes=tuple(boxes), verified=verified)

        return self.update_frames(recording, [frame_index], update)[0]

    def update_frames(
        self, recording: str, frame_indices: Iterable[int], update: FrameUpdate
    ) -> list[FrameAnnotation]:
        """Apply `update` to each frame in one transaction; returns the frames it changed,
        with their new versions. An exception from `update` rolls everything back."""
        changed: list[FrameAnnotation] = []
        now_utc = datetime.now(UTC).isoformat(timespec="milliseconds")
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                for frame_index in frame_indices:
                    current = self._read(recording, frame_index)
                    new = update(current)
                    if new is None:
                        continue
                    new = replace(new, version=current.version + 1, updated_utc=now_utc)
                    self._write(new)
                    changed.append(new)
                self._db.execute("COMMIT")
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
        return changed

    def classes(self) -> list[str]:
        """The project's class list, the default class first; `bowl` until one is set."""
        with self._lock:
            rows = self._db.execute("SELECT name FROM classes ORDER BY position").fetchall()
        return [row[0] for row in rows] or [DEFAULT_CLASS]

    def set_classes(self, names: Sequence[str]) -> None:
        """Replace the class list (the first one is the default class)."""
        if not names or len(set(names)) != len(names):
            raise ValueError("the class list must be non-empty and without repeats")
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                self._db.execute("DELETE FROM classes")
                self._db.executemany(
                    "INSERT INTO classes (position, name) VALUES (?, ?)", enumerate(names)
                )
                self._db.execute("COMMIT")
            except BaseException:
                self._db.execute("ROLLBACK")
                raise

    def _read(self, recording: str, frame_index: int) -> FrameAnnotation:
        row = self._db.execute(
            "SELECT frame_index, boxes_json, verified, version, updated_utc FROM frames "
            "WHERE recording = ? AND frame_index = ?",
            (recording, frame_index),
        ).fetchone()
        if row is None:
            return FrameAnnotation(recording, frame_index, (), False, 0, None)
        return _annotation(recording, *row)

    def _write(self, annotation: FrameAnnotation) -> None:
        self._db.execute(
            "INSERT OR REPLACE INTO frames "
            "(recording, frame_index, boxes_json, verified, version, updated_utc) "
            "VALUES (?, ?, ?, ?, ?, ?)",
            (
                annotation.recording,
                annotation.frame_index,
                json.dumps([labeled.to_dict() for labeled in annotation.boxes]),
                int(annotation.verified),
                annotation.version,
                annotation.updated_utc,
            ),
        )


def _annotation(
    recording: str,
    frame_index: int,
    boxes_json: str,
    verified: int,
    version: int,
    updated_utc: str,
) -> FrameAnnotation:
    boxes = tuple(LabeledBox.from_dict(values) for values in json.loads(boxes_json))
    return FrameAnnotation(recording, frame_index, boxes, bool(verified), version, updated_utc)
