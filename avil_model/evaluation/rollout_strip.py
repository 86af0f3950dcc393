"""Image strips of rollouts: camera frames across a trial, side by side, in one PNG."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

STRIP_PERIOD_S = 0.5  # a frame is kept this often (simulated time)
STRIP_FRAMES = 10  # at most this many, evenly spaced, make the strip
_CAPTION_PX = 18


def write_strip(frames: list[tuple[float, np.ndarray]], path: Path, title: str) -> Path:
    """Write up to STRIP_FRAMES of the (time s, RGB) frames as one captioned PNG row."""
    if not frames:
        raise ValueError(f"{path}: no frames for the strip")
    chosen = np.unique(np.linspace(0, len(frames) - 1, min(STRIP_FRAMES, len(frames))).round())
    tiles = []
    for index in chosen.astype(int):
        time_s, rgb = frames[index]
        caption = np.full((_CAPTION_PX, rgb.shape[1], 3), 255, dtype=np.uint8)
        cv2.putText(
            caption,
            f"{time_s:.1f} s",
            (4, _CAPTION_PX - 5),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            (20, 20, 20),
            1,
            cv2.LINE_AA,
        )
        tiles.append(np.vstack([caption, rgb]))
    header = np.full((_CAPTION_PX + 4, sum(tile.shape[1] for tile in tiles), 3), 255, np.uint8)
    cv2.putText(
        header,
        title,
        (4, _CAPTION_PX - 2),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.45,
        (20, 20, 20),
        1,
        cv2.LINE_AA,
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), np.vstack([header, np.hstack(tiles)])[:, :, ::-1]):
        raise OSError(f"{path}: could not write the PNG")
    return path
