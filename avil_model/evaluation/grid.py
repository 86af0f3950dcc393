"""The evaluation grid: which trials run, each with a deterministic scene seed.

The paper tests every bowl × food × position five times for AVIL and the baseline, and the
distractor scene (TG bowl at P1, each food, five trials) with and without distractors. Both
methods see the same scene (same bowl jitter, same food packing) in the same trial.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, field
from typing import Any

from collector.sim.conditions import PAPER_CONDITIONS, ConditionSet, lookup
from collector.sim.scene_config import SceneConfig
from collector.sim.scene_seed import scene_seed

METHODS: tuple[str, ...] = ("avil", "baseline")
DISTRACTOR_TEST_BOWL = "TG"
DISTRACTOR_TEST_POSITION = "P1"


@dataclass(frozen=True)
class Trial:
    """One rollout to run."""

    method: str  # one of METHODS, or the name of a policy given by import path
    bowl: str
    food: str
    position: str
    distractors: bool
    trial_index: int
    seed: int  # scene seed: bowl jitter, food packing, distractor placement
    bowl_fixed: bool = True  # False: a free bowl the spoon can push
    conditions: ConditionSet = field(
        default_factory=lambda: PAPER_CONDITIONS, compare=False, repr=False
    )

    def scene_config(self) -> SceneConfig:
        """The scene this trial runs in."""
        return SceneConfig(
            bowl=self.bowl,
            food=self.food,
            position=self.position,
            distractors=self.distractors,
            seed=self.seed,
            bowl_fixed=self.bowl_fixed,
            conditions=self.conditions,
        )

    @property
    def key(self) -> str:
        """A stable identifier, used to resume an interrupted evaluation."""
        scene = "distractors" if self.distractors else "clear"
        scene += "" if self.bowl_fixed else "-free-bowl"
        return f"{self.method}/{self.bowl}/{self.food}/{self.position}/{scene}/{self.trial_index}"

    def to_dict(self) -> dict[str, Any]:
        """The trial's row fields: its condition names, not the whole condition set."""
        row = asdict(self)
        del row["conditions"]
        return row


@dataclass(frozen=True)
class GridSpec:
    """Which methods, conditions and how many trials of each; empty condition tuples mean
    every name of `conditions`. A method is one of METHODS or the name of a policy given by
    import path; the runner checks that each has its policy (`EvaluationConfig`)."""

    methods: tuple[str, ...] = METHODS
    bowls: tuple[str, ...] = ()
    foods: tuple[str, ...] = ()
    positions: tuple[str, ...] = ()
    trials: int = 5
    distractor_test: bool = True
    base_seed: int = 0
    bowl_fixed: bool = True  # False: every scene's bowl is free (SceneConfig.bowl_fixed)
    conditions: ConditionSet = field(default_factory=lambda: PAPER_CONDITIONS)

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise ValueError(f"trials must be at least 1, got {self.trials}")
        for kind, names, table in (
            ("bowl", self.bowls, self.conditions.bowls),
            ("food", self.foods, self.conditions.foods),
            ("position", self.positions, self.conditions.positions_m),
        ):
            for name in names:
                lookup(kind, name, table)
        if not self.methods:
            raise ValueError(f"no method to evaluate; valid: {', '.join(METHODS)}")


def build_grid(spec: GridSpec) -> list[Trial]:
    """Every trial the spec names, main grid first, then the distractor scenes."""
    bowls = spec.bowls or tuple(spec.conditions.bowls)
    foods = spec.foods or tuple(spec.conditions.foods)
    positions = spec.positions or tuple(spec.conditions.positions_m)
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
            conditions=spec.conditions,
        )
        for method in spec.methods
        for bowl, food, position, distractors in scenes
        for index in range(spec.trials)
    ]
