"""The values a recording carries per frame and per episode, independent of their encoding."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


class RecordingError(ValueError):
    """A file that is not a readable avil recording; the message names the file and why."""

    def __init__(self, path: Path | str, problem: str) -> None:
        super().__init__(f"{path}: {problem}")
        self.path = Path(path)
        self.problem = problem


@dataclass(frozen=True)
class BowlBoxPx:
    """The bowl's axis-aligned box in the image, in pixels: origin at the top-left corner of
    the top-left pixel, +x right, +y down."""

    x_min_px: float
    y_min_px: float
    x_max_px: float
    y_max_px: float
    label: str

    def __post_init__(self) -> None:
        if not (self.x_min_px <= self.x_max_px and self.y_min_px <= self.y_max_px):
            raise ValueError(f"box corners out of order: {self}")


@dataclass(frozen=True)
class SpoonTipPose:
    """The spoon tip's pose in the world frame: T_world_tip."""

    position_m: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float]  # unit quaternion, scalar last


@dataclass(frozen=True)
class FoodState:
    """Where the food pieces are at one frame; the four counts add up to all pieces."""

    pieces_in_spoon: int
    pieces_in_bowl: int
    pieces_spilled: int  # outside the bowl footprint and below its rim
    pieces_other: int  # on the rim, stuck under the spoon, or anywhere else

    def __post_init__(self) -> None:
        if (
            min(self.pieces_in_spoon, self.pieces_in_bowl, self.pieces_spilled, self.pieces_other)
            < 0
        ):
            raise ValueError(f"piece counts must be >= 0: {self}")


@dataclass(frozen=True)
class Outcome:
    """How the episode went: the automatic success score, and the operator's correction."""

    score: float  # 1 / 0.7 / 0, from the food state after the hold
    score_override: float | None = None

    @property
    def effective_score(self) -> float:
        return self.score if self.score_override is None else self.score_override
