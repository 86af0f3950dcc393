"""`FrameSource`: open recordings shared by the server's threads, one lock per file.

A `Recording` has one read position, so each open file is used by one thread at a time.
A file that changed on disk since it was opened (size or modification time) is reopened.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

from collector.recording.reader import Recording, open_recording

_Result = TypeVar("_Result")


@dataclass
class _OpenRecording:
    stat_key: tuple[int, int]  # (size in bytes, modification time in ns)
    recording: Recording
    lock: threading.Lock


class FrameSource:
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._open: dict[Path, _OpenRecording] = {}

    def read(self, path: Path, read: Callable[[Recording], _Result]) -> _Result:
        """Run `read` on the open recording at `path`, holding that file's lock."""
        entry = self._entry(path)
        with entry.lock:
            return read(entry.recording)

    def frame_jpeg(self, path: Path, index: int) -> bytes:
        return self.read(path, lambda recording: recording.frame_jpeg(index))

    def close(self) -> None:
        with self._lock:
            for entry in self._open.values():
                with entry.lock:
                    entry.recording.close()
            self._open.clear()

    def _entry(self, path: Path) -> _OpenRecording:
        stat = path.stat()
        stat_key = (stat.st_size, stat.st_mtime_ns)
        with self._lock:
            entry = self._open.get(path)
            if entry is not None and entry.stat_key == stat_key:
                return entry
            if entry is not None:
                with entry.lock:
                    entry.recording.close()
            entry = _OpenRecording(stat_key, open_recording(path), threading.Lock())
            self._open[path] = entry
            return entry
