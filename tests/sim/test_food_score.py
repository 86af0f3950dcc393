"""The food-state summary and the paper's success score on constructed states."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from collector.recording.types import FoodState
from collector.sim.bowl import floor_thickness_m
from collector.sim.feeding_sim import FeedingSim
from collector.sim.food_state import success_score
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig, ScoreThresholds


@pytest.fixture(scope="module")
def sim() -> FeedingSim:
    return FeedingSim(build_scene(SceneConfig(food_pieces=12)), settle_s=0.0)


def _place(sim: FeedingSim, in_spoon: int, spilled: int) -> None:
    """Put the first pieces in the spoon cup, the next on the table, the rest in the bowl."""
    scene, data = sim.scene, sim.data
    mujoco.mj_forward(sim.model, data)
    cup_pos = data.xpos[scene.cup_body_id]
    cup_rot = data.xmat[scene.cup_body_id].reshape(3, 3)
    radius = scene.food.piece_radius_m
    floor_z = floor_thickness_m(scene.bowl) + radius
    for index, adr in enumerate(scene.food_qpos_adr):
        if index < in_spoon:
            offset_cup = np.array([0.0, (index - in_spoon / 2) * 2.2 * radius * 0.5, radius])
            position = cup_pos + cup_rot @ offset_cup
        elif index < in_spoon + spilled:
            position = np.append(scene.bowl_xy_m + np.array([0.20, 0.03 * index]), radius)
        else:
            position = np.append(scene.bowl_xy_m + np.array([0.0, 0.012 * (index % 4)]), floor_z)
        data.qpos[adr : adr + 3] = position
        data.qpos[adr + 3 : adr + 7] = [1, 0, 0, 0]
    mujoco.mj_forward(sim.model, data)


@pytest.mark.parametrize(
    ("in_spoon", "spilled", "expected_score"),
    [(3, 0, 1.0), (3, 2, 0.7), (0, 0, 0.0), (0, 4, 0.0)],
)
def test_score_of_constructed_states(
    sim: FeedingSim, in_spoon: int, spilled: int, expected_score: float
) -> None:
    _place(sim, in_spoon, spilled)
    state = sim.food_state()
    assert state == FoodState(
        in_spoon=in_spoon, in_bowl=12 - in_spoon - spilled, spilled=spilled, elsewhere=0
    )
    assert sim.success_score() == expected_score


def test_thresholds_change_the_verdict() -> None:
    state = FoodState(in_spoon=2, in_bowl=10, spilled=1, elsewhere=0)
    assert success_score(state, ScoreThresholds()) == 0.7
    assert success_score(state, ScoreThresholds(max_pieces_spilled_for_clean=1)) == 1.0
    assert success_score(state, ScoreThresholds(min_pieces_acquired=3)) == 0.0
