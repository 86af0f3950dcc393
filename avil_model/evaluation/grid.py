"""The evaluation grid: which trials run, each with a deterministic scene seed.

The paper tests every bowl × food × position five times for AVIL and the baseline, and the
distractor scene (TG bowl at P1, each food, five trials) with and without distractors. Both
methods see the same scene (same bowl jitter, same food packing) in the same trial.
"""

from __future__ import annotations

import hashlib
import itertools
from dataclasses import asdict, dataclass
from typing import Any

from collector.sim.conditions import BOWLS, FOODS, POSITIONS_M, lookup

METHODS: tuple[str, ...] = ("avil", "baseline")
DISTRACTOR_TEST_BOWL = "TG"
DISTRACTOR_TEST_POSITION = "P1"


@dataclass(frozen=True)
class Trial:
    """One rollout to run."""

    method: str  # one of METHODS
    bowl: str
    food: str
    position: str
    distractors: bool
    trial_index: int
    seed: int  # scene seed: bowl jitter, food packing, distractor placement
    bowl_fixed: bool  # False: a free bowl the spoon can push

    @property
    def key(self) -> str:
        """A stable identifier, used to resume an interrupted evaluation."""
        scene = "distractors" if self.distractors else "clear"
        scene += "" if self.bowl_fixed else "-free-bowl"
        return f"{self.method}/{self.bowl}/{self.food}/{self.position}/{scene}/{self.trial_index}"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class GridSpec:
    """Which conditions and how many trials of each; empty tuples mean every name."""

    methods: tuple[str, ...] = METHODS
    bowls: tuple[str, ...] = ()
    foods: tuple[str, ...] = ()
    positions: tuple[str, ...] = ()
    trials: int = 5
    distractor_test: bool = True
    base_seed: int = 0
    bowl_fixed: bool = True  # False: every scene's bowl is free (SceneConfig.bowl_fixed)

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise ValueError(f"trials must be at least 1, got {self.trials}")
        for kind, names, table in (
            ("method", self.methods, dict.fromkeys(METHODS)),
            ("bowl", self.bowls, BOWLS),
            ("food", self.foods, FOODS),
            ("position", self.positions, POSITIONS_M),
        ):
            for name in names:
                lookup(kind, name, table)
        if not self.methods:
            raise ValueError(f"no method to evaluate; valid: {', '.join(METHODS)}")


def scene_seed(base_seed: int, bowl: str, food: str, position: str, trial_index: int) -> int:
    """Deterministic per scene and trial, independent of the method and the grid's size."""
    text = f"{base_seed}/{bowl}/{food}/{position}/{trial_index}"
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "little")


def build_grid(spec: GridSpec) -> list[Trial]:
    """Every trial the spec names, main grid first, then the distractor scenes."""
    bowls = spec.bowls or tuple(BOWLS)
    foods = spec.foods or tuple(FOODS)
    positions = spec.positions or tuple(POSITIONS_M)
    scenes = [
        (bowl, food, position, False)
        for bowl, food, position in itertools.product(bowls, foods, positions)
    ]
    if (
        spec.distractor_test
        and DISTRACTOR_TEST_BOWL in bowls
        and DISTRACTOR_TEST_POSITION in (positions)
    ):
        scenes += [(DISTRACTOR_TEST_BOWL, food, DISTRACTOR_TEST_POSITION, True) for food in foods]
    return [
        Trial(
            method=method,
            bowl=bowl,
            food=food,
            position=position,
            distractors=distractors,
            trial_index=index,
            seed=scene_seed(spec.base_seed, bowl, food, position, index),
            bowl_fixed=spec.bowl_fixed,
        )
        for method in spec.methods
        for bowl, food, position, distractors in scenes
        for index in range(spec.trials)
    ]
