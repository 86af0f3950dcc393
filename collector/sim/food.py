"""Food: free rigid pieces packed into the bowl, drawn with cheap low-detail spheres."""

from __future__ import annotations

import mujoco
import numpy as np

from collector.sim import collision
from collector.sim.bowl import floor_thickness_m, inner_radius_m
from collector.sim.conditions import BowlSpec, FoodSpec
from collector.sim.food_bonds import add_bond_candidates

FOOD_PIECE_PREFIX = "food_"
_PACKING_FRACTION = 0.55  # random loose packing of spheres, a little under 0.64


def piece_count(bowl: BowlSpec, food: FoodSpec) -> int:
    """Pieces that fill `bowl` to the food's fill depth at loose packing, capped."""
    depth = min(food.fill_depth_m, bowl.depth_m * 0.7)
    radius_bottom = bowl.floor_radius_m
    radius_top = float(inner_radius_m(bowl, floor_thickness_m(bowl) + depth))
    frustum_volume = (
        np.pi * depth / 3 * (radius_bottom**2 + radius_bottom * radius_top + radius_top**2)
    )
    piece_volume = 4.0 / 3.0 * np.pi * food.piece_radius_m**3
    return int(min(food.max_pieces, frustum_volume * _PACKING_FRACTION / piece_volume))


def initial_positions_m(
    bowl: BowlSpec, food: FoodSpec, count: int, rng: np.random.Generator
) -> np.ndarray:
    """(count, 3) piece centres in the bowl frame: hexagonal layers from the floor up.

    Pieces start a little apart and slightly jittered; a short settle lets them fall into
    a natural heap.
    """
    radius = food.piece_radius_m
    spacing = 2.15 * radius
    height = floor_thickness_m(bowl) + radius * 1.1
    positions: list[np.ndarray] = []
    layer = 0
    while len(positions) < count:
        usable = float(inner_radius_m(bowl, height - radius)) - radius * 1.4
        offset = (layer % 2) * spacing / 2
        span = np.arange(-usable, usable + 1e-9, spacing)
        for row, y in enumerate(span * np.sqrt(3) / 2):
            for x in span + offset + (row % 2) * spacing / 2:
                if x * x + y * y <= usable * usable:
                    positions.append(np.array([x, y, height]))
        height += spacing * 0.9
        layer += 1
    chosen = np.array(positions[:count]).reshape(-1, 3)
    chosen[:, :2] += rng.uniform(-0.1, 0.1, size=(len(chosen), 2)) * radius
    return chosen


def add_food(
    spec: mujoco.MjSpec,
    bowl: BowlSpec,
    food: FoodSpec,
    count: int,
    bowl_xy_m: tuple[float, float],
    rng: np.random.Generator,
) -> None:
    """Add `count` free pieces of `food` packed in the bowl standing at `bowl_xy_m`, and the
    candidate bonds of a cohesive food."""
    material = f"food_{food.name}"
    spec.add_material(name=material, rgba=list(food.rgba), specular=0.3, shininess=0.3)
    positions_m = initial_positions_m(bowl, food, count, rng) + np.array([*bowl_xy_m, 0.0])
    names = [f"{FOOD_PIECE_PREFIX}{index}" for index in range(count)]
    for name, position in zip(names, positions_m, strict=True):
        body = spec.worldbody.add_body(name=name, pos=position)
        body.add_freejoint()
        geom = body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[food.piece_radius_m, 0, 0],
            mass=food.piece_mass_kg,
            friction=list(food.friction),
            condim=food.condim,
            solref=list(food.solref),
            solimp=list(food.solimp),
            material=material,
            priority=1,  # food decides its own contacts: liquid stays frictionless on walls
        )
        collision.assign(geom, collision.FOOD)
    add_bond_candidates(spec, food, names, positions_m)
