"""Cohesion of semi-solid food: soft bonds between touching pieces that tear when stretched.

Jelly holds together at rest and tears where the spoon cuts it. At build time every pair of
pieces starting close together gets an inactive MuJoCo `connect` equality. When the food
has settled, `FoodBonds.form` switches on the bonds of pieces that now touch, anchored at
their current midpoint, so the settled heap is the bonds' rest shape; the bonds' softness
(`FoodSpec.bond_solref`) lets the jelly squash and wobble. After every control tick `tear`
switches off bonds stretched past `FoodSpec.bond_break_strain`; a torn bond stays torn until
the next reset.
"""

from __future__ import annotations

import mujoco
import numpy as np

from collector.sim.conditions import FoodSpec

BOND_PREFIX = "food_bond_"
_CANDIDATE_REACH_DIAMETERS = 1.7  # pairs this close at build time may bond later
_TOUCH_REACH_DIAMETERS = 1.1  # settled pieces this close are bonded


def add_bond_candidates(
    spec: mujoco.MjSpec, food: FoodSpec, body_names: list[str], positions_m: np.ndarray
) -> None:
    """Add an inactive soft bond for each pair of pieces that start near each other."""
    if food.bond_solref is None:
        return
    reach_m = _CANDIDATE_REACH_DIAMETERS * 2 * food.piece_radius_m
    distances = np.linalg.norm(positions_m[:, None] - positions_m[None], axis=-1)
    for first, second in zip(*np.nonzero(np.triu(distances < reach_m, k=1)), strict=True):
        spec.add_equality(
            name=f"{BOND_PREFIX}{first}_{second}",
            type=mujoco.mjtEq.mjEQ_CONNECT,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=body_names[first],
            name2=body_names[second],
            active=False,
            solref=list(food.bond_solref),
        )


class FoodBonds:
    """The bonds of one scene's food, formed after settling and torn by stretching."""

    def __init__(self, model: mujoco.MjModel, food: FoodSpec) -> None:
        self.model = model
        self.food = food
        self.equality_ids = np.array(
            [
                index
                for index in range(model.neq)
                if model.equality(index).name.startswith(BOND_PREFIX)
            ],
            dtype=int,
        )
        self._first = model.eq_obj1id[self.equality_ids]
        self._second = model.eq_obj2id[self.equality_ids]
        self._rest_length_m = np.zeros(len(self.equality_ids))

    def form(self, data: mujoco.MjData) -> int:
        """Bond every pair that touches now, at its current spacing; return the count."""
        if len(self.equality_ids) == 0:
            return 0
        first_pos, second_pos = data.xpos[self._first], data.xpos[self._second]
        lengths = np.linalg.norm(first_pos - second_pos, axis=1)
        touching = lengths < _TOUCH_REACH_DIAMETERS * 2 * self.food.piece_radius_m
        midpoints = (first_pos + second_pos) / 2
        first_rot = data.xmat[self._first].reshape(-1, 3, 3)
        second_rot = data.xmat[self._second].reshape(-1, 3, 3)
        anchor_first = np.einsum("nji,nj->ni", first_rot, midpoints - first_pos)
        anchor_second = np.einsum("nji,nj->ni", second_rot, midpoints - second_pos)
        self.model.eq_data[self.equality_ids, 0:3] = anchor_first
        self.model.eq_data[self.equality_ids, 3:6] = anchor_second
        data.eq_active[self.equality_ids] = touching
        self._rest_length_m = lengths
        return int(touching.sum())

    def tear(self, data: mujoco.MjData) -> None:
        """Switch off the bonds stretched past the break strain."""
        if len(self.equality_ids) == 0:
            return
        lengths = np.linalg.norm(data.xpos[self._first] - data.xpos[self._second], axis=1)
        stretched = lengths > self._rest_length_m * (1.0 + self.food.bond_break_strain)
        data.eq_active[self.equality_ids[stretched]] = 0

    def active_count(self, data: mujoco.MjData) -> int:
        return int(data.eq_active[self.equality_ids].sum())
