"""Every paper bowl holds each food to the same depth: a bowl's size is not also a fill level."""

from __future__ import annotations

import numpy as np
import pytest

from collector.sim.bowl import floor_thickness_m
from collector.sim.conditions import BOWLS, FOODS
from collector.sim.feeding_sim import FeedingSim
from collector.sim.food import piece_count
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig

SAME_DEPTH_TOLERANCE_M = 0.003


def settled_top_above_floor_m(bowl: str, food: str) -> float:
    """The 90th percentile of the piece centres' heights above the bowl's inner floor, after
    the food has settled for a second."""
    scene = build_scene(SceneConfig(bowl=bowl, food=food, position="P1", seed=3))
    sim = FeedingSim(scene)
    sim.hold(1.0)
    bowl_floor_z_m = scene.T_world_bowl(sim.data.qpos)[2, 3] + floor_thickness_m(scene.bowl)
    return float(np.percentile(sim.food_positions_m[:, 2] - bowl_floor_z_m, 90))


@pytest.mark.parametrize("food", FOODS)
def test_no_paper_bowl_is_capped_below_its_fill(food: str) -> None:
    spec = FOODS[food]
    counts = {bowl: piece_count(BOWLS[bowl], spec) for bowl in BOWLS}
    assert max(counts.values()) < spec.max_pieces, counts


@pytest.mark.parametrize("food", FOODS)
def test_settled_food_stands_as_deep_in_every_bowl(food: str) -> None:
    tops_m = {bowl: settled_top_above_floor_m(bowl, food) for bowl in BOWLS}

    assert max(tops_m.values()) - min(tops_m.values()) < SAME_DEPTH_TOLERANCE_M, tops_m
