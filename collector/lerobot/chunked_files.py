"""`ChunkedFiles`: the numbered files one kind of dataset content goes into, in order.

LeRobot's v3.0 layout puts episodes one after another into a file until the file reaches its
size limit, then starts the next file; every `layout.CHUNK_SIZE` files start a new chunk
folder (`chunk-000/file-000`, ..., `chunk-000/file-999`, `chunk-001/file-000`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from collector.lerobot import layout


@dataclass
class ChunkedFiles:
    """Where the next episode of one kind goes; `advance` once a file is full."""

    root: Path  # the dataset folder
    template: str  # a path template with {chunk_index} and {file_index}, e.g. layout.DATA_PATH
    size_limit_bytes: int  # a file that reached this takes no new episode
    chunk_index: int = 0
    file_index: int = 0

    @property
    def path(self) -> Path:
        """The current file, its folder created."""
        path = self.root / self.template.format(
            chunk_index=self.chunk_index, file_index=self.file_index
        )
        path.parent.mkdir(parents=True, exist_ok=True)
        return path

    def is_full(self, size_bytes: int) -> bool:
        return size_bytes >= self.size_limit_bytes

    def advance(self) -> None:
        """Move on to the next file, and to the next chunk after `layout.CHUNK_SIZE` files."""
        self.file_index += 1
        if self.file_index == layout.CHUNK_SIZE:
            self.chunk_index, self.file_index = self.chunk_index + 1, 0
