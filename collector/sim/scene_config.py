"""`SceneConfig`: every condition of one simulated feeding episode, by name."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from collector.recording.contract import DEFAULT_CONTROL_HZ, SCENE_KEY_PLACED_BOWL_XY
from collector.sim.conditions import (
    PAPER_CONDITIONS,
    PAPER_DISTRACTOR_SET,
    ConditionSet,
    lists_as_tuples,
)


@dataclass(frozen=True)
class ScoreThresholds:
    """How a food-state summary becomes the paper's success score (1 / 0.7 / 0).

    Score 1: at least `min_pieces_acquired` pieces in the spoon and at most
    `max_pieces_spilled_for_clean` pieces spilled; 0.7: acquired but more spilled;
    0: fewer than `min_pieces_acquired` in the spoon.
    """

    min_pieces_acquired: int = 1
    max_pieces_spilled_for_clean: int = 0


@dataclass(frozen=True)
class CameraConfig:
    """The static RGB camera, a RealSense D435 colour stream in its 4:3 modes."""

    width_px: int = 320
    height_px: int = 240
    fovy_deg: float = 42.5  # D435 colour vertical field of view
    pos_m: tuple[float, float, float] = (0.08, 1.26, 0.70)  # world frame
    target_m: tuple[float, float, float] = (0.07, 0.30, 0.06)  # point the optical axis meets


@dataclass(frozen=True)
class SceneConfig:
    """The named conditions of one episode; `build_scene` turns it into a MuJoCo model.

    Names refer to `conditions`: the paper's by default, or a set loaded from a TOML file.
    """

    bowl: str = "TG"  # a bowl of `conditions`
    food: str = "granular"  # a food of `conditions`
    position: str = "P1"  # a position of `conditions`: the bowl centre's nominal (x, y)
    jitter_m: float = 0.02  # bowl placed uniformly within ±jitter_m of the position, x and y
    distractors: bool = False  # the props of `distractor_set` on the table
    distractor_set: str = PAPER_DISTRACTOR_SET  # a distractor set of `conditions`
    bowl_fixed: bool = True  # False: a free bowl the spoon can push (collector.sim.bowl)
    seed: int = 0  # drives jitter, distractor placement and food packing
    camera: CameraConfig = dataclasses.field(default_factory=CameraConfig)
    score: ScoreThresholds = dataclasses.field(default_factory=ScoreThresholds)
    robot_mjcf: Path | None = None  # a UR5e MJCF of your own; None: the packaged Menagerie one
    food_pieces: int | None = None  # override the food's piece count; None: fill to its depth
    control_rate_hz: float = DEFAULT_CONTROL_HZ  # joint-target updates per simulated second
    physics_substeps: int = 8  # physics steps per control tick (timestep = 1/(rate*substeps))
    conditions: ConditionSet = dataclasses.field(default_factory=lambda: PAPER_CONDITIONS)

    def __post_init__(self) -> None:
        # Looks every name up, so an unknown one fails here with the valid names listed.
        self.conditions.only(self.bowl, self.food, self.position, self.distractor_set)
        if self.jitter_m < 0:
            raise ValueError(f"jitter_m must be >= 0, got {self.jitter_m}")
        if self.food_pieces is not None and self.food_pieces < 0:
            raise ValueError(f"food_pieces must be >= 0, got {self.food_pieces}")
        if self.control_rate_hz <= 0 or self.physics_substeps < 1:
            raise ValueError("control_rate_hz must be > 0 and physics_substeps >= 1")

    def with_bowl_at(self, xy_m: tuple[float, float], name: str = "placed") -> SceneConfig:
        """This scene with its bowl standing exactly at `xy_m` (robot base frame, no
        jitter), a position of that `name` added to its conditions."""
        point = (float(xy_m[0]), float(xy_m[1]))
        return dataclasses.replace(
            self,
            position=name,
            jitter_m=0.0,
            conditions=self.conditions.with_positions({name: point}),
        )

    @property
    def timestep_s(self) -> float:
        return 1.0 / (self.control_rate_hz * self.physics_substeps)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (paths as strings) for metadata and configs on disk. Of the
        condition set it keeps the entries this scene uses, so a recording describes its
        own bowl, food, position and props."""
        used = self.conditions.only(self.bowl, self.food, self.position, self.distractor_set)
        as_dict = dataclasses.asdict(dataclasses.replace(self, conditions=used))
        as_dict["robot_mjcf"] = None if self.robot_mjcf is None else str(self.robot_mjcf)
        return as_dict

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> SceneConfig:
        """Inverse of `to_dict`, also of a recording's scene metadata (the placement a
        station adds is dropped: it follows from the config); unknown keys are a one-line
        error naming them."""
        values = {key: value for key, value in values.items() if key != SCENE_KEY_PLACED_BOWL_XY}
        known = {field.name for field in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown scene config keys: {', '.join(unknown)}")
        if "camera" in values:
            values["camera"] = CameraConfig(**lists_as_tuples(values["camera"]))
        if "score" in values:
            values["score"] = ScoreThresholds(**values["score"])
        if "conditions" in values:
            values["conditions"] = PAPER_CONDITIONS.merged(
                ConditionSet.from_dict(values["conditions"])
            )
        if values.get("robot_mjcf") is not None:
            values["robot_mjcf"] = Path(values["robot_mjcf"])
        return cls(**values)
