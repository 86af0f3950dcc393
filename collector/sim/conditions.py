"""The named experimental conditions of the AVIL paper: bowls, foods, positions, distractors.

Sizes are metres, masses kilograms, colours linear RGBA. Positions are in the world frame,
whose origin is the robot base on the table top, +y pointing away from the robot over the
table, +z up.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TypeVar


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
    # Cap that keeps physics + rendering real-time on 2 cores. In the 18 cm bowl it leaves
    # granular and liquid food about 2/3 as deep as in the glass bowl (top piece centres
    # 1.3 and 1.0 cm above the floor, against 2.0 and 1.6 cm).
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
            max_pieces=170,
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
            max_pieces=220,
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
            max_pieces=45,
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

_Value = TypeVar("_Value")


def lookup(kind: str, name: str, table: Mapping[str, _Value]) -> _Value:
    """Return `table[name]`, or raise a one-line ValueError that lists the valid names."""
    try:
        return table[name]
    except KeyError:
        valid = ", ".join(table)
        raise ValueError(f"unknown {kind} {name!r}; valid: {valid}") from None
