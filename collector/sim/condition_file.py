"""A lab's own conditions from a TOML file: bowls, foods (fill), positions, distractor sets.

    [bowls.soup_bowl]                    # a bowl is diameters, depth, wall, colour
    top_diameter_m = 0.16                # inner diameter at the rim
    floor_diameter_m = 0.10              # inner diameter at the floor
    depth_m = 0.05                       # inner depth, floor to rim
    wall_m = 0.003                       # wall thickness
    rgba = [0.9, 0.3, 0.2, 1.0]          # linear RGBA; [r, g, b] means opaque
    transparent = false                  # optional: default alpha < 1
    description = "red ceramic soup bowl"  # optional

    [foods.shallow_cereal]               # a paper food with another fill
    base = "granular"                    # one of the paper's foods
    fill_depth_m = 0.012                 # optional overrides: fill_depth_m, max_pieces, rgba
    description = "a thin layer of cereal"

    [positions]                          # bowl centres (x, y) in metres, robot base frame
    near_left = [-0.20, 0.45]

    [distractor_sets]                    # props from: water_bottle, apple, jelly_jar, knife
    fruit = ["apple"]

The file's entries are added to the paper's (an entry of the same name replaces the paper's).
Every mistake is a one-line `ValueError` naming the file and the field.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import tomllib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from collector.sim.conditions import (
    DISTRACTORS,
    PAPER_CONDITIONS,
    BowlSpec,
    ConditionSet,
    FoodSpec,
)
from collector.sim.table_region import check_reachable

BOWL_TOP_DIAMETER_RANGE_M = (0.09, 0.30)
"""The spoon's 55 mm cup needs room to turn in the bowl; the table's reach bounds the top."""
BOWL_DEPTH_RANGE_M = (0.02, 0.12)
BOWL_WALL_RANGE_M = (0.001, 0.02)
_SECTIONS = ("bowls", "foods", "positions", "distractor_sets")
_NAME = re.compile(r"[A-Za-z0-9_.+-]{1,64}")
_BOWL_KEYS = {
    "top_diameter_m",
    "floor_diameter_m",
    "depth_m",
    "wall_m",
    "rgba",
    "transparent",
    "description",
}
_FOOD_OVERRIDES = {"fill_depth_m", "max_pieces", "rgba", "description"}


def load_conditions(path: Path, base: ConditionSet = PAPER_CONDITIONS) -> ConditionSet:
    """`base` with the bowls, foods, positions and distractor sets of the TOML file added."""
    try:
        document = tomllib.loads(Path(path).read_text())
    except OSError as error:
        raise ValueError(f"{path}: cannot read: {error.strerror or error}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None
    return base.merged(parse_conditions(document, str(path)))


def conditions_from_file(path: Path | None) -> ConditionSet:
    """The paper's conditions, with the file's added when a path is given (for CLIs)."""
    return PAPER_CONDITIONS if path is None else load_conditions(path)


def add_conditions_argument(parser: argparse.ArgumentParser) -> None:
    """`--conditions TOML` on a command line; read it with `conditions_from_file`."""
    parser.add_argument(
        "--conditions",
        type=Path,
        metavar="TOML",
        help="a file of your own bowls, foods, positions and distractor sets, added to the paper's",
    )


def parse_conditions(document: Mapping[str, Any], source: str) -> ConditionSet:
    """The condition set a parsed TOML document describes; `source` names it in errors."""
    _refuse_unknown(document, set(_SECTIONS), source)
    bowls, foods, positions, distractor_sets = (
        _section(document, key, source) for key in _SECTIONS
    )
    return ConditionSet(
        bowls={
            name: _bowl(name, _table(spec, f"{source}: bowls.{name}"), f"{source}: bowls.{name}")
            for name, spec in bowls.items()
        },
        foods={
            name: _food(name, _table(spec, f"{source}: foods.{name}"), f"{source}: foods.{name}")
            for name, spec in foods.items()
        },
        positions_m={
            name: _position(xy, f"{source}: positions.{name}") for name, xy in positions.items()
        },
        distractor_sets={
            name: _props(props, f"{source}: distractor_sets.{name}")
            for name, props in distractor_sets.items()
        },
    )


def _bowl(name: str, spec: Mapping[str, Any], where: str) -> BowlSpec:
    _refuse_unknown(spec, _BOWL_KEYS, where)
    top = _number(spec, "top_diameter_m", where, BOWL_TOP_DIAMETER_RANGE_M)
    floor = _number(spec, "floor_diameter_m", where, (0.02, top))
    depth = _number(spec, "depth_m", where, BOWL_DEPTH_RANGE_M)
    wall = _number(spec, "wall_m", where, BOWL_WALL_RANGE_M)
    rgba = _rgba(spec.get("rgba", (0.9, 0.9, 0.9, 1.0)), f"{where}.rgba")
    transparent = spec.get("transparent", rgba[3] < 1.0)
    if not isinstance(transparent, bool):
        raise ValueError(f"{where}.transparent: must be true or false, got {transparent!r}")
    return BowlSpec(
        name=name,
        description=_text(spec, "description", where, default=f"{name}, {top * 100:g} cm across"),
        top_radius_m=top / 2,
        floor_radius_m=floor / 2,
        depth_m=depth,
        wall_thickness_m=wall,
        rgba=rgba,
        transparent=transparent,
    )


def _food(name: str, spec: Mapping[str, Any], where: str) -> FoodSpec:
    _refuse_unknown(spec, _FOOD_OVERRIDES | {"base"}, where)
    base_name = spec.get("base")
    if base_name not in PAPER_CONDITIONS.foods:
        valid = ", ".join(PAPER_CONDITIONS.foods)
        raise ValueError(f"{where}.base: must be one of {valid}, got {base_name!r}")
    base = PAPER_CONDITIONS.foods[base_name]
    changes: dict[str, Any] = {"name": name}
    if "fill_depth_m" in spec:
        changes["fill_depth_m"] = _number(spec, "fill_depth_m", where, (0.005, 0.08))
    if "max_pieces" in spec:
        changes["max_pieces"] = _integer(spec, "max_pieces", where, (1, 1000))
    if "rgba" in spec:
        changes["rgba"] = _rgba(spec["rgba"], f"{where}.rgba")
    if "description" in spec:
        changes["description"] = _text(spec, "description", where, default="")
    return dataclasses.replace(base, **changes)


def _position(xy: Any, where: str) -> tuple[float, float]:
    if (
        not isinstance(xy, list)
        or len(xy) != 2
        or not all(_is_finite_number(value) for value in xy)
    ):
        raise ValueError(f"{where}: must be [x, y] in metres, got {xy!r}")
    point = (float(xy[0]), float(xy[1]))
    check_reachable(point, where)
    return point


def _props(props: Any, where: str) -> tuple[str, ...]:
    if not isinstance(props, list) or not props:
        raise ValueError(f"{where}: must be a non-empty list of props, got {props!r}")
    for prop in props:
        if prop not in DISTRACTORS:
            raise ValueError(f"{where}: unknown prop {prop!r}; valid: {', '.join(DISTRACTORS)}")
    if len(set(props)) != len(props):
        raise ValueError(f"{where}: lists a prop twice")
    return tuple(props)


def _section(document: Mapping[str, Any], key: str, source: str) -> Mapping[str, Any]:
    """The section's table; its entry names go into recording names, so they are refused
    unless made of letters, digits and `_ - . +`."""
    section = _table(document.get(key, {}), f"{source}: {key}")
    for name in section:
        if not _NAME.fullmatch(name):
            raise ValueError(
                f"{source}: {key}.{name!r}: a name may hold only letters, digits and _ - . +"
            )
    return section


def _table(value: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ValueError(f"{where}: must be a table, got {value!r}")
    return value


def _refuse_unknown(table: Mapping[str, Any], known: set[str], where: str) -> None:
    unknown = sorted(set(table) - known)
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r}; valid: {', '.join(sorted(known))}")


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_finite_number(value: Any) -> bool:
    return _is_number(value) and math.isfinite(value)


def _is_integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _checked(
    spec: Mapping[str, Any],
    key: str,
    where: str,
    bounds: tuple[float, float],
    accepts: Callable[[Any], bool],
    kind: str,
) -> Any:
    if key not in spec:
        raise ValueError(f"{where}.{key}: missing")
    value = spec[key]
    if not accepts(value) or not bounds[0] <= value <= bounds[1]:
        raise ValueError(
            f"{where}.{key}: must be {kind} in [{bounds[0]:g}, {bounds[1]:g}], got {value!r}"
        )
    return value


def _number(spec: Mapping[str, Any], key: str, where: str, bounds: tuple[float, float]) -> float:
    return float(_checked(spec, key, where, bounds, _is_finite_number, "a number"))


def _integer(spec: Mapping[str, Any], key: str, where: str, bounds: tuple[int, int]) -> int:
    return int(_checked(spec, key, where, bounds, _is_integer, "an integer"))


def _rgba(value: Any, where: str) -> tuple[float, float, float, float]:
    if (
        not isinstance(value, list | tuple)
        or len(value) not in (3, 4)
        or not all(_is_number(channel) and 0.0 <= channel <= 1.0 for channel in value)
    ):
        raise ValueError(f"{where}: must be [r, g, b] or [r, g, b, a] in 0..1, got {value!r}")
    channels = [float(channel) for channel in value]
    red, green, blue, alpha = (*channels, 1.0) if len(channels) == 3 else channels
    return (red, green, blue, alpha)


def _text(spec: Mapping[str, Any], key: str, where: str, default: str) -> str:
    value = spec.get(key, default)
    if not isinstance(value, str):
        raise ValueError(f"{where}.{key}: must be a string, got {value!r}")
    return value
