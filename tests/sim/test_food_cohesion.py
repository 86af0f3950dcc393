"""Semi-solid food holds together at rest and tears when a piece is pulled away."""

from __future__ import annotations

import mujoco
import numpy as np

from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig


def test_jelly_bonds_hold_at_rest_and_tear_when_stretched() -> None:
    sim = FeedingSim(build_scene(SceneConfig(food="semi-solid", seed=2)))
    formed = sim.bonds.active_count(sim.data)
    assert formed >= sim.scene.food_count
    sim.hold(1.0)
    assert sim.bonds.active_count(sim.data) == formed

    adr = sim.scene.food_qpos_adr[0]
    sim.data.qpos[adr : adr + 3] += np.array([0.0, 0.0, 0.05])
    mujoco.mj_forward(sim.model, sim.data)
    sim.step(sim.joint_targets_rad)
    assert sim.bonds.active_count(sim.data) < formed
    assert sim.is_finite()


def test_granular_and_liquid_food_have_no_bonds() -> None:
    for food in ("granular", "liquid"):
        sim = FeedingSim(build_scene(SceneConfig(food=food, food_pieces=10)), settle_s=0.1)
        assert len(sim.bonds.equality_ids) == 0
        assert sim.bonds.active_count(sim.data) == 0
