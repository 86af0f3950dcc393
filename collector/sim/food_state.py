"""Where the food is, and the paper's success score computed from it.

The paper scores a scoop 1 when food is acquired with no spillage, 0.7 when food is
acquired with some spillage, and 0 on failure. Here "acquired" and "spilled" are counts of
pieces, with thresholds in `ScoreThresholds`:

- in spoon: inside the cup's outline in the cup body's own frame, from its floor up to
  `_HEAP_HEIGHT_M` (heaped pieces count);
- in bowl: within the bowl's inner footprint, below the rim;
- spilled: outside the bowl's outer footprint and below the rim (table, floor);

both in the bowl's frame at its pose now, which a free bowl changes when pushed;
- elsewhere: the rest (on the rim, stuck under or beside the spoon, in the air); these are
  neither acquired nor spilled.

Score only after the spoon has been lifted and held still, when loose pieces have fallen.
"""

from __future__ import annotations

import numpy as np

from collector.recording.types import FoodState
from collector.sim.bowl import rim_height_m
from collector.sim.scene import Scene
from collector.sim.scene_config import ScoreThresholds

_HEAP_HEIGHT_M = 0.035


def food_state(
    scene: Scene,
    food_pos_world_m: np.ndarray,
    cup_pos_world_m: np.ndarray,
    cup_rot: np.ndarray,
    T_world_bowl: np.ndarray,
) -> FoodState:
    """Classify each piece (world positions) against the bowl's and the spoon cup's poses."""
    radius = scene.food.piece_radius_m
    pieces = np.atleast_2d(food_pos_world_m)
    in_cup_frame = (pieces - cup_pos_world_m) @ cup_rot
    half_width = scene.spoon.cup_width_m / 2
    half_length = scene.spoon.cup_length_m / 2
    in_outline = (in_cup_frame[:, 0] / half_width) ** 2 + (in_cup_frame[:, 1] / half_length) ** 2
    in_spoon = (
        (in_outline <= 1.0) & (in_cup_frame[:, 2] > 0) & (in_cup_frame[:, 2] < _HEAP_HEIGHT_M)
    )

    in_bowl_frame = (pieces - T_world_bowl[:3, 3]) @ T_world_bowl[:3, :3]
    radial = np.linalg.norm(in_bowl_frame[:, :2], axis=1)
    below_rim = in_bowl_frame[:, 2] < rim_height_m(scene.bowl) + radius
    in_bowl = ~in_spoon & below_rim & (radial < scene.bowl.top_radius_m)
    outside = radial > scene.bowl.top_radius_m + 2 * scene.bowl.wall_thickness_m + radius
    spilled = ~in_spoon & (in_bowl_frame[:, 2] < rim_height_m(scene.bowl)) & outside
    count_in_spoon, count_in_bowl, count_spilled = (
        int(in_spoon.sum()),
        int(in_bowl.sum()),
        int(spilled.sum()),
    )
    return FoodState(
        in_spoon=count_in_spoon,
        in_bowl=count_in_bowl,
        spilled=count_spilled,
        elsewhere=len(pieces) - count_in_spoon - count_in_bowl - count_spilled,
    )


def success_score(state: FoodState, thresholds: ScoreThresholds) -> float:
    """The paper's metric: 1 acquired and clean, 0.7 acquired with spillage, 0 otherwise."""
    if state.in_spoon < thresholds.min_pieces_acquired:
        return 0.0
    if state.spilled > thresholds.max_pieces_spilled_for_clean:
        return 0.7
    return 1.0
