"""`SqliteLabelStore`: the `LabelStore` in one SQLite file (WAL) beside the recordings.

    store = SqliteLabelStore(default_db_path(Path("recordings")))
    current = store.get("ep0001.mcap", 12)
    store.save("ep0001.mcap", 12, boxes, verified=True, base_version=current.version)

The MCAP files are never written. Each change is one transaction, committed with
`synchronous=FULL` before it returns, so an acknowledged save survives the process being
killed.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from collections.abc import Iterable, Sequence
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path

from labeler.annotation import DEFAULT_CLASS, FrameAnnotation, LabeledBox
from labeler.label_store import FrameUpdate, LabelStore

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


def default_db_path(recordings_folder: Path) -> Path:
    """The SQLite label store of a recordings folder: a file inside it."""
    return Path(recordings_folder) / DB_FILE_NAME


class SqliteLabelStore(LabelStore):
    """One connection shared by the server's threads, serialized by a lock; `save` and
    `progress` come from `LabelStore`."""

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

    def __enter__(self) -> SqliteLabelStore:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def get(self, recording: str, frame_index: int) -> FrameAnnotation:
        with self._lock:
            return self._read(recording, frame_index)

    def frames(self, recording: str) -> dict[int, FrameAnnotation]:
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

    def update_frames(
        self, recording: str, frame_indices: Iterable[int], update: FrameUpdate
    ) -> list[FrameAnnotation]:
        """One transaction, rolled back when `update` raises."""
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
        with self._lock:
            rows = self._db.execute("SELECT name FROM classes ORDER BY position").fetchall()
        return [row[0] for row in rows] or [DEFAULT_CLASS]

    def set_classes(self, names: Sequence[str]) -> None:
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
