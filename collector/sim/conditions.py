"""The named experimental conditions of the AVIL paper: bowls, foods, positions, distractors.

Sizes are metres, masses kilograms, colours linear RGBA. Positions are in the world frame,
whose origin is the robot base on the table top, +y pointing away from the robot over the
table, +z up.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeVar


@dataclass(frozen=True)
class BowlSpec:
    """A bowl as a flared surface of revolution: floor disc, sloped wall, rounded rim."""

    name: str
    description: str
    top_radius_m: float  # inner radius at the rim
    floor_radius_m: float  # inner radius at the floor
    depth_m: float  # inner depth, floor to rim
    wall_thickness_m: float
    rgba: tuple[float, float, float, float]
    transparent: bool


@dataclass(frozen=True)
class FoodSpec:
    """Food as free rigid pieces; their contact parameters decide how it behaves."""

    name: str
    description: str
    piece_radius_m: float
    piece_mass_kg: float
    friction: tuple[float, float, float]  # sliding, torsional, rolling
    condim: int  # 1: frictionless (flows), 3: sliding friction, 4+: torsion too
    solref: tuple[float, float]  # contact time constant (s), damping ratio: softness
    solimp: tuple[float, float, float, float, float]  # dmin, dmax, width, midpoint, power
    fill_depth_m: float  # target depth of the food layer in the bowl
    # Cap that keeps physics + rendering real-time on 2 cores: above every paper bowl's count,
    # so each of them is filled to `fill_depth_m`; it only bounds a condition file's large bowl.
    max_pieces: int
    rgba: tuple[float, float, float, float]
    # Cohesion: soft bonds between touching pieces that tear when stretched (None: no bonds).
    bond_solref: tuple[float, float] | None = None  # bond stiffness as (time constant s, damping)
    bond_break_strain: float = 0.0  # a bond tears past this relative stretch


BOWLS: dict[str, BowlSpec] = {
    spec.name: spec
    for spec in (
        BowlSpec(
            "TG",
            "transparent glass bowl, 15 cm across",
            0.070,
            0.045,
            0.052,
            0.004,
            (0.80, 0.90, 0.95, 0.28),
            transparent=True,
        ),
        BowlSpec(
            "PS",
            "small light-blue plastic bowl, 12 cm across",
            0.056,
            0.038,
            0.045,
            0.003,
            (0.55, 0.78, 0.95, 1.0),
            transparent=False,
        ),
        BowlSpec(
            "PM",
            "medium white plastic bowl, 14 cm across",
            0.066,
            0.044,
            0.050,
            0.003,
            (0.93, 0.93, 0.91, 1.0),
            transparent=False,
        ),
        BowlSpec(
            "PL",
            "large cyan plastic bowl, 18 cm across",
            0.086,
            0.056,
            0.056,
            0.003,
            (0.10, 0.75, 0.80, 1.0),
            transparent=False,
        ),
    )
}

FOODS: dict[str, FoodSpec] = {
    spec.name: spec
    for spec in (
        FoodSpec(
            "granular",
            "cereal-like rigid pieces that roll little and pile up",
            piece_radius_m=0.005,
            piece_mass_kg=0.0004,
            friction=(0.8, 0.005, 0.0001),
            condim=3,
            solref=(0.02, 1.0),
            solimp=(0.9, 0.95, 0.001, 0.5, 2.0),
            fill_depth_m=0.022,
            max_pieces=300,
            rgba=(0.86, 0.62, 0.28, 1.0),
        ),
        FoodSpec(
            "liquid",
            "small frictionless droplets that flow, slosh and level out",
            piece_radius_m=0.0042,
            piece_mass_kg=0.0003,
            friction=(0.01, 0.0, 0.0),
            condim=1,
            solref=(0.02, 1.0),
            solimp=(0.9, 0.95, 0.001, 0.5, 2.0),
            fill_depth_m=0.020,
            max_pieces=450,
            rgba=(0.35, 0.60, 0.95, 0.75),
        ),
        FoodSpec(
            "semi-solid",
            "soft jelly pieces bonded into a cohesive mass that squashes and tears",
            piece_radius_m=0.010,
            piece_mass_kg=0.0045,
            friction=(1.0, 0.01, 0.001),
            condim=3,
            solref=(0.03, 0.6),
            solimp=(0.5, 0.9, 0.004, 0.5, 2.0),
            fill_depth_m=0.030,
            max_pieces=60,
            rgba=(0.90, 0.20, 0.35, 0.85),
            bond_solref=(0.05, 1.0),
            bond_break_strain=0.05,
        ),
    )
}

POSITIONS_M: dict[str, tuple[float, float]] = {
    "P1": (0.00, 0.50),  # straight in front of the robot
    "P2": (0.50, 0.15),  # to the robot's right, low: a straight move from start hits the rim
    "P3": (-0.35, 0.40),  # to the robot's left
}
"""Nominal bowl centre (x, y) on the table for each named position, world frame."""

DISTRACTORS: tuple[str, ...] = ("water_bottle", "apple", "jelly_jar", "knife")
"""The kitchen props the scene can place; the paper's distractor test uses all four."""

PAPER_DISTRACTOR_SET = "paper"

_Value = TypeVar("_Value")


def lookup(kind: str, name: str, table: Mapping[str, _Value]) -> _Value:
    """Return `table[name]`, or raise a one-line ValueError that lists the valid names."""
    try:
        return table[name]
    except KeyError:
        valid = ", ".join(table)
        raise ValueError(f"unknown {kind} {name!r}; valid: {valid}") from None


@dataclass(frozen=True)
class ConditionSet:
    """Named bowls, foods, bowl positions (x, y on the table) and distractor sets.

    `PAPER_CONDITIONS` holds the paper's; `collector.sim.condition_file.load_conditions`
    adds a lab's own from a TOML file. A scene names one entry of each kind.
    """

    bowls: dict[str, BowlSpec]
    foods: dict[str, FoodSpec]
    positions_m: dict[str, tuple[float, float]]
    distractor_sets: dict[str, tuple[str, ...]]  # name -> props of DISTRACTORS

    def bowl(self, name: str) -> BowlSpec:
        return lookup("bowl", name, self.bowls)

    def food(self, name: str) -> FoodSpec:
        return lookup("food", name, self.foods)

    def position_m(self, name: str) -> tuple[float, float]:
        return lookup("position", name, self.positions_m)

    def distractor_set(self, name: str) -> tuple[str, ...]:
        return lookup("distractor set", name, self.distractor_sets)

    def merged(self, other: ConditionSet) -> ConditionSet:
        """This set with `other`'s entries added; an entry of `other` replaces one of the
        same name."""
        return ConditionSet(
            bowls={**self.bowls, **other.bowls},
            foods={**self.foods, **other.foods},
            positions_m={**self.positions_m, **other.positions_m},
            distractor_sets={**self.distractor_sets, **other.distractor_sets},
        )

    def with_positions(self, positions_m: Mapping[str, tuple[float, float]]) -> ConditionSet:
        """This set with more named points (a sweep's grid, a demo's placement)."""
        return dataclasses.replace(self, positions_m={**self.positions_m, **positions_m})

    def with_bowls(self, bowls: Mapping[str, BowlSpec]) -> ConditionSet:
        return dataclasses.replace(self, bowls={**self.bowls, **bowls})

    def only(self, bowl: str, food: str, position: str, distractor_set: str) -> ConditionSet:
        """The entries one scene uses: what its recording's metadata carries."""
        return ConditionSet(
            bowls={bowl: self.bowl(bowl)},
            foods={food: self.food(food)},
            positions_m={position: self.position_m(position)},
            distractor_sets={distractor_set: self.distractor_set(distractor_set)},
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: specs as dicts, tuples as lists."""
        return {
            "bowls": {name: dataclasses.asdict(spec) for name, spec in self.bowls.items()},
            "foods": {name: dataclasses.asdict(spec) for name, spec in self.foods.items()},
            "positions_m": {name: list(xy) for name, xy in self.positions_m.items()},
            "distractor_sets": {name: list(props) for name, props in self.distractor_sets.items()},
        }

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> ConditionSet:
        """Inverse of `to_dict`."""
        return cls(
            bowls={
                name: BowlSpec(**lists_as_tuples(spec))
                for name, spec in values.get("bowls", {}).items()
            },
            foods={
                name: FoodSpec(**lists_as_tuples(spec))
                for name, spec in values.get("foods", {}).items()
            },
            positions_m={
                name: (float(xy[0]), float(xy[1]))
                for name, xy in values.get("positions_m", {}).items()
            },
            distractor_sets={
                name: tuple(props) for name, props in values.get("distractor_sets", {}).items()
            },
        )


def lists_as_tuples(values: Mapping[str, Any]) -> dict[str, Any]:
    """`values` with list values as tuples: a frozen spec's fields read back from JSON."""
    return {
        key: tuple(value) if isinstance(value, list) else value for key, value in values.items()
    }


PAPER_CONDITIONS = ConditionSet(
    bowls=dict(BOWLS),
    foods=dict(FOODS),
    positions_m=dict(POSITIONS_M),
    distractor_sets={PAPER_DISTRACTOR_SET: DISTRACTORS},
)
"""The paper's bowls, foods, positions and its one distractor set."""
