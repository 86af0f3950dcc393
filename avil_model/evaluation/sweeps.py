"""Generalisation sweeps: one bowl and food moved over the table, or scaled through sizes.

A sweep is an ordinary evaluation grid (`GridSpec`) whose condition set gains generated
entries: a positions sweep adds one named position per point of `reachable_grid(step_m)`
(named like `x+0.10_y+0.50`, its coordinates in metres), a bowl-size sweep adds one bowl per
top diameter (named like `D0.12`). The runner then treats them as any other condition: the
same results.jsonl, resume, progress and workers. Sweeps run without distractors.

A scaled bowl keeps the shape of its floor-to-rim slope: the top and floor radii both scale
with the top diameter. Its depth and wall thickness stay the base bowl's, so the sweep
changes one thing, the width the spoon has to work in (the paper's bowls differ in depth by
only 1.1 cm between 12 and 18 cm across); the food fills each bowl to the same depth.
"""

from __future__ import annotations

import dataclasses
import math

from avil_model.evaluation.grid import METHODS, GridSpec
from collector.sim.condition_file import BOWL_TOP_DIAMETER_RANGE_M
from collector.sim.conditions import PAPER_CONDITIONS, BowlSpec, ConditionSet, lookup
from collector.sim.table_region import reachable_grid

SWEEPS: tuple[str, ...] = ("positions", "bowl-size")
DEFAULT_STEP_M = 0.10
DEFAULT_DIAMETERS_M = "0.09:0.22:0.01"
"""LOW:HIGH:STEP in metres, both ends included: from below PS (11.2 cm) to above PL (17.2 cm)."""
MIN_STEP_M = 0.001
"""Sweep points and sizes are named to the millimetre, so a finer step would repeat names."""


@dataclasses.dataclass(frozen=True)
class SweepTarget:
    """What a sweep moves or scales, and how it is evaluated."""

    bowl: str = "TG"
    food: str = "granular"
    position: str = "P1"  # where a bowl-size sweep stands its bowls
    methods: tuple[str, ...] = METHODS
    trials: int = 5  # per point or size
    base_seed: int = 0
    conditions: ConditionSet = dataclasses.field(default_factory=lambda: PAPER_CONDITIONS)


def _metres(value_m: float, sign: str = "") -> str:
    """`value_m` to the centimetre, or to the millimetre when it is not a whole centimetre
    (grid values `MIN_STEP_M` or more apart keep distinct names)."""
    value_m = 0.0 if abs(value_m) < 1e-9 else value_m
    decimals = 2 if math.isclose(round(value_m, 2), value_m, abs_tol=1e-9) else 3
    return f"{value_m:{sign}.{decimals}f}"


def position_name(xy_m: tuple[float, float]) -> str:
    """A sweep point's name: its coordinates, e.g. `x+0.10_y+0.50`."""
    return f"x{_metres(xy_m[0], '+')}_y{_metres(xy_m[1], '+')}"


def bowl_name(top_diameter_m: float) -> str:
    """A sized bowl's name: its top diameter, e.g. `D0.12`."""
    return f"D{_metres(top_diameter_m)}"


def _check_step(step_m: float, what: str) -> None:
    if not step_m >= MIN_STEP_M:
        raise ValueError(f"{what}: step must be at least {MIN_STEP_M:g} m, got {step_m:g}")


def sweep_positions(step_m: float) -> dict[str, tuple[float, float]]:
    """The named points of a positions sweep: the reachable table on a `step_m` grid."""
    _check_step(step_m, "--sweep-step-m")
    points = [(round(float(x), 6), round(float(y), 6)) for x, y in reachable_grid(step_m)]
    named = {position_name(xy_m): xy_m for xy_m in points}
    if not named:
        raise ValueError(f"--sweep-step-m: a {step_m:g} m grid has no point within reach")
    return named


def positions_sweep(step_m: float, target: SweepTarget) -> GridSpec:
    """The target's bowl and food at every point of the reachable table, `step_m` apart."""
    points = sweep_positions(step_m)
    return GridSpec(
        methods=target.methods,
        bowls=(target.bowl,),
        foods=(target.food,),
        positions=tuple(points),
        trials=target.trials,
        distractor_test=False,
        base_seed=target.base_seed,
        conditions=target.conditions.with_positions(points),
    )


def parse_diameters(text: str) -> list[float]:
    """Top diameters from `LOW:HIGH:STEP` in metres, both ends included."""
    parts = text.split(":")
    try:
        low, high, step = (float(part) for part in parts)
    except ValueError:
        raise ValueError(
            f"--sweep-diameters-m: expected LOW:HIGH:STEP in metres, got {text!r}"
        ) from None
    _check_step(step, "--sweep-diameters-m")
    if high < low:
        raise ValueError(f"--sweep-diameters-m: empty range {low:g} to {high:g} m")
    allowed_low, allowed_high = BOWL_TOP_DIAMETER_RANGE_M
    if low < allowed_low or high > allowed_high:
        raise ValueError(
            f"--sweep-diameters-m: {low:g}–{high:g} m leaves the bowl sizes the scene builds "
            f"({allowed_low:g}–{allowed_high:g} m)"
        )
    count = math.floor((high - low) / step + 1e-6) + 1
    return [round(low + index * step, 6) for index in range(count)]


def scaled_bowl(base: BowlSpec, top_diameter_m: float, name: str) -> BowlSpec:
    """`base` widened or narrowed to `top_diameter_m`: both radii scale, depth and wall stay."""
    scale = top_diameter_m / (2 * base.top_radius_m)
    return dataclasses.replace(
        base,
        name=name,
        description=f"{base.name} scaled to {top_diameter_m * 100:g} cm across",
        top_radius_m=top_diameter_m / 2,
        floor_radius_m=base.floor_radius_m * scale,
    )


def bowl_size_sweep(diameters_m: list[float], target: SweepTarget) -> GridSpec:
    """The target's bowl scaled to each top diameter, with its food, at its position."""
    base = target.conditions.bowl(target.bowl)
    names = [bowl_name(diameter_m) for diameter_m in diameters_m]
    bowls = {
        name: scaled_bowl(base, diameter_m, name)
        for name, diameter_m in zip(names, diameters_m, strict=True)
    }
    return GridSpec(
        methods=target.methods,
        bowls=tuple(bowls),
        foods=(target.food,),
        positions=(target.position,),
        trials=target.trials,
        distractor_test=False,
        base_seed=target.base_seed,
        conditions=target.conditions.with_bowls(bowls),
    )


def sweep_grid(sweep: str, target: SweepTarget, step_m: float, diameters_m: str) -> GridSpec:
    """The grid of the named sweep: `positions` uses `step_m`, `bowl-size` the
    `LOW:HIGH:STEP` text `diameters_m`."""
    lookup("sweep", sweep, dict.fromkeys(SWEEPS))
    if sweep == "positions":
        return positions_sweep(step_m, target)
    return bowl_size_sweep(parse_diameters(diameters_m), target)
