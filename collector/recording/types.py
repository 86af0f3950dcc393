"""The values a recording holds, as plain numpy types: no simulator needed to read them.

The camera's intrinsics, the bowl's box in the image, the food-state counts, the spoon tip's
pose and the episode's outcome. The simulation produces them (`collector.sim`); a real
station produces those it can measure.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np


class RecordingError(ValueError):
    """A file that is not a readable avil recording; the message names the file and why, in
    one line (line breaks that a damaged file's text brings in are shown as spaces)."""

    def __init__(self, path: Path | str, problem: str) -> None:
        problem = " ".join(problem.splitlines())
        super().__init__(f"{path}: {problem}")
        self.path = Path(path)
        self.problem = problem


@dataclass(frozen=True)
class SpoonTipPose:
    """The spoon tip's pose in the world frame: T_world_tip."""

    position_m: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float]  # unit quaternion, scalar last

    @classmethod
    def from_rotation(cls, position_m: np.ndarray, rotation_world_tip: np.ndarray) -> SpoonTipPose:
        """From a position and a 3x3 rotation, as `FeedingSim.tip_pose()` returns them."""
        x, y, z, w = quaternion_xyzw(rotation_world_tip)
        px, py, pz = (float(value) for value in position_m)
        return cls((px, py, pz), (x, y, z, w))


def quaternion_xyzw(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w), w >= 0, of a 3x3 rotation matrix.

    Shepperd's method: it divides by the largest of the four squared components, so it stays
    accurate near every rotation angle.
    """
    m = np.asarray(rotation, dtype=np.float64).reshape(3, 3)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    squares = np.array([trace, m[0, 0], m[1, 1], m[2, 2]])
    largest = int(np.argmax(squares))
    if largest == 0:
        s = 2.0 * np.sqrt(1.0 + trace)
        w, x, y, z = (
            s / 4,
            (m[2, 1] - m[1, 2]) / s,
            (m[0, 2] - m[2, 0]) / s,
            (m[1, 0] - m[0, 1]) / s,
        )
    elif largest == 1:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (
            (m[2, 1] - m[1, 2]) / s,
            s / 4,
            (m[0, 1] + m[1, 0]) / s,
            (m[0, 2] + m[2, 0]) / s,
        )
    elif largest == 2:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (
            (m[0, 2] - m[2, 0]) / s,
            (m[0, 1] + m[1, 0]) / s,
            s / 4,
            (m[1, 2] + m[2, 1]) / s,
        )
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (
            (m[1, 0] - m[0, 1]) / s,
            (m[0, 2] + m[2, 0]) / s,
            (m[1, 2] + m[2, 1]) / s,
            s / 4,
        )
    quat = np.array([x, y, z, w]) * (1.0 if w >= 0 else -1.0)
    quat /= np.linalg.norm(quat)
    return tuple(float(value) for value in quat)


@dataclass(frozen=True)
class Outcome:
    """How the episode went: the automatic success score, and the operator's correction."""

    score: float  # 1 / 0.7 / 0, from the food state after the hold
    score_override: float | None = None

    @property
    def effective_score(self) -> float:
        return self.score if self.score_override is None else self.score_override


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels, no distortion (the render is an ideal pinhole)."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float

    @property
    def K(self) -> np.ndarray:
        """3x3 camera matrix."""
        return np.array(
            [[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]]
        )


@dataclass(frozen=True)
class BoxPx:
    """Axis-aligned box in pixels, (0, 0) at the image's top-left corner, max exclusive."""

    x_min: float
    y_min: float
    x_max: float
    y_max: float

    @property
    def centre_px(self) -> tuple[float, float]:
        """(u, v) of the box's centre in pixels."""
        return (self.x_min + self.x_max) / 2, (self.y_min + self.y_max) / 2

    @property
    def area_px(self) -> float:
        return max(0.0, self.x_max - self.x_min) * max(0.0, self.y_max - self.y_min)

    def iou(self, other: BoxPx) -> float:
        inner = BoxPx(
            max(self.x_min, other.x_min),
            max(self.y_min, other.y_min),
            min(self.x_max, other.x_max),
            min(self.y_max, other.y_max),
        )
        union = self.area_px + other.area_px - inner.area_px
        return inner.area_px / union if union > 0 else 0.0

    def clipped(self, width_px: int, height_px: int) -> BoxPx:
        return BoxPx(
            float(np.clip(self.x_min, 0, width_px)),
            float(np.clip(self.y_min, 0, height_px)),
            float(np.clip(self.x_max, 0, width_px)),
            float(np.clip(self.y_max, 0, height_px)),
        )


def box_of_mask(mask: np.ndarray) -> BoxPx | None:
    """Box of the true pixels of a (H, W) mask (pixel edges), or None when it is empty."""
    rows = np.flatnonzero(mask.any(axis=1))
    columns = np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0:
        return None
    return BoxPx(float(columns[0]), float(rows[0]), float(columns[-1] + 1), float(rows[-1] + 1))


@dataclass(frozen=True)
class FoodState:
    """Counts of food pieces by where they are."""

    in_spoon: int
    in_bowl: int
    spilled: int
    elsewhere: int

    @property
    def total(self) -> int:
        return self.in_spoon + self.in_bowl + self.spilled + self.elsewhere

    def to_dict(self) -> dict[str, int]:
        return asdict(self)
