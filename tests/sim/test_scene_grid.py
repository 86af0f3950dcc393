"""Every condition of the paper's grid compiles and rests stably with the arm still."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from collector.sim.conditions import BOWLS, FOODS, POSITIONS_M
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig

GRID = list(itertools.product(BOWLS, FOODS, POSITIONS_M, (False, True)))


@pytest.mark.parametrize(("bowl", "food", "position", "distractors"), GRID)
def test_condition_rests_stably_for_two_seconds(
    bowl: str, food: str, position: str, distractors: bool
) -> None:
    scene = build_scene(
        SceneConfig(bowl=bowl, food=food, position=position, distractors=distractors, seed=3)
    )
    sim = FeedingSim(scene)
    start_joints = sim.joint_positions_rad
    sim.hold(2.0)

    assert sim.is_finite()
    assert sim.warning_counts() == {}
    state = sim.food_state()
    assert state.total == scene.food_count > 0
    assert state.in_bowl == state.total, state
    assert np.max(np.abs(sim.joint_positions_rad - start_joints)) < 1e-3
    if distractors:
        assert len(scene.distractor_xy_m) == 4
