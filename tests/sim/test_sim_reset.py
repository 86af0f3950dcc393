"""A reset puts the scene back exactly as a fresh one: the settled food is restored, not
re-simulated, and the physics goes on from it step for step as from a first settling."""

from __future__ import annotations

import numpy as np
import pytest

from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig

STEPS = 30
PUSH_RAD = np.array([0.05, -0.04, 0.03, 0.0, 0.02, 0.0])


def _moved(sim: FeedingSim) -> np.ndarray:
    """Steps the arm away from its targets and returns the joints and food after it."""
    target = sim.joint_targets_rad + PUSH_RAD
    for _ in range(STEPS):
        sim.step(target)
    return np.concatenate([sim.data.qpos, sim.data.qvel])


@pytest.mark.parametrize("food", ["granular", "semi-solid"])
def test_a_reset_scene_goes_on_exactly_as_a_fresh_one(food: str) -> None:
    config = SceneConfig(food=food, seed=3)
    fresh = FeedingSim(build_scene(config))
    reused = FeedingSim(build_scene(config))
    _moved(reused)
    reused.reset(qpos_rad=reused.joint_targets_rad + PUSH_RAD)  # another start pose between
    reused.reset()

    assert reused.time_s == 0.0
    assert np.array_equal(reused.joint_targets_rad, fresh.joint_targets_rad)
    assert np.array_equal(reused.data.eq_active, fresh.data.eq_active)
    assert np.array_equal(_moved(reused), _moved(fresh))
    assert reused.food_state() == fresh.food_state()


def test_a_reset_from_another_start_pose_settles_there() -> None:
    sim = FeedingSim(build_scene(SceneConfig(food_pieces=20)), settle_s=0.2)
    start_rad = sim.joint_positions_rad
    other_rad = start_rad + PUSH_RAD
    sim.reset(qpos_rad=other_rad, settle_s=0.2)
    assert np.allclose(sim.joint_positions_rad, other_rad, atol=2e-3)
    sim.reset(settle_s=0.2)
    assert np.allclose(sim.joint_positions_rad, start_rad, atol=1e-9)
