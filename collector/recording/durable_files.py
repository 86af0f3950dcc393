"""Make a write survive a power cut: fsync a file or a folder by path.

A rename is durable only once the folder that holds it is synced; writers of recordings
and checkpoints sync the file, rename it, then sync the folder.
"""

from __future__ import annotations

import os
from pathlib import Path


def fsync_path(path: Path) -> None:
    """Flush a file's or a folder's data and metadata to the disk."""
    descriptor = os.open(path, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)
