"""Values of a recording that the scene has no type for: the spoon tip pose, the outcome.

The bowl box and the food state are the scene's own `collector.sim.bowl_box.BoxPx` and
`collector.sim.food_state.FoodState`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np


class RecordingError(ValueError):
    """A file that is not a readable avil recording; the message names the file and why."""

    def __init__(self, path: Path | str, problem: str) -> None:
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
        quat_wxyz = np.zeros(4)
        mujoco.mju_mat2Quat(quat_wxyz, np.asarray(rotation_world_tip, dtype=np.float64).ravel())
        w, x, y, z = (float(value) for value in quat_wxyz)
        px, py, pz = (float(value) for value in position_m)
        return cls((px, py, pz), (x, y, z, w))


@dataclass(frozen=True)
class Outcome:
    """How the episode went: the automatic success score, and the operator's correction."""

    score: float  # 1 / 0.7 / 0, from the food state after the hold
    score_override: float | None = None

    @property
    def effective_score(self) -> float:
        return self.score if self.score_override is None else self.score_override
