"""Feature statistics as LeRobot keeps them: per episode in the episode metadata, and over the
whole dataset in `meta/stats.json`.

Each feature gets `min`, `max`, `mean`, `std`, `count` and the quantiles `q01` ... `q99`
(`layout.QUANTILES`), the shapes of LeRobot's `compute_episode_stats` (its
`compute_stats.py`): a vector feature's statistics are vectors of its length, a scalar's are
shape (1,), an image feature's are per channel, shape (3, 1, 1), of pixel values scaled to
[0, 1]; `count` is the number of frames, shape (1,). These are exact, not estimates: vectors
from all their values, images from a 256-bin histogram per channel of every pixel of every
frame (a uint8 image has no other values), so the dataset's statistics are those of all its
frames rather than an average over episodes.
"""

from __future__ import annotations

import numpy as np

from collector.lerobot import layout

Stats = dict[str, np.ndarray]
"""One feature's statistics by name (`mean`, `q01`, ...)."""


def vector_stats(values: np.ndarray) -> Stats:
    """Statistics of a (frames,) or (frames, n) array over its frames."""
    columns = values.reshape(len(values), -1).astype(np.float64)
    stats = {
        "min": columns.min(axis=0),
        "max": columns.max(axis=0),
        "mean": columns.mean(axis=0),
        "std": columns.std(axis=0),
        "count": np.array([len(values)]),
    }
    quantiles = np.quantile(columns, layout.QUANTILES, axis=0)
    stats.update(
        {layout.quantile_key(q): row for q, row in zip(layout.QUANTILES, quantiles, strict=True)}
    )
    return stats


class ImageHistogram:
    """Pixel counts per channel and value of RGB frames, added one frame at a time."""

    def __init__(self) -> None:
        self.counts = np.zeros((3, 256), dtype=np.int64)
        self.frames = 0

    def add(self, rgb: np.ndarray) -> None:
        for channel in range(3):
            self.counts[channel] += np.bincount(rgb[..., channel].ravel(), minlength=256)
        self.frames += 1

    def merged(self, other: ImageHistogram) -> ImageHistogram:
        total = ImageHistogram()
        total.counts = self.counts + other.counts
        total.frames = self.frames + other.frames
        return total

    def stats(self) -> Stats:
        """Per-channel statistics of the pixel values / 255, each of shape (3, 1, 1); a
        quantile is the smallest value at or below which that share of the pixels lies."""
        values = np.arange(256, dtype=np.float64) / 255.0
        pixels = self.counts.sum(axis=1)
        mean = self.counts @ values / pixels
        variance = self.counts @ values**2 / pixels - mean**2
        cumulative = np.cumsum(self.counts, axis=1)
        present = self.counts > 0
        stats = {
            "min": values[present.argmax(axis=1)],
            "max": values[255 - present[:, ::-1].argmax(axis=1)],
            "mean": mean,
            "std": np.sqrt(np.maximum(variance, 0.0)),
        }
        for quantile in layout.QUANTILES:
            index = (cumulative >= quantile * pixels[:, None]).argmax(axis=1)
            stats[layout.quantile_key(quantile)] = values[index]
        shaped = {name: value.reshape(3, 1, 1) for name, value in stats.items()}
        return {**shaped, "count": np.array([self.frames])}


def as_json(stats: dict[str, Stats]) -> dict[str, dict[str, list]]:
    """Statistics by feature as JSON-ready nested lists."""
    return {
        feature: {name: value.tolist() for name, value in values.items()}
        for feature, values in stats.items()
    }
