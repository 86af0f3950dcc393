"""The physics can scoop: a scripted scoop lifts granular food out of the TG bowl at P1."""

from __future__ import annotations

from collector.expert.scoop import run_scoop
from collector.sim.bowl import rim_height_m
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig


def test_scripted_scoop_lifts_granular_food_from_tg_at_p1() -> None:
    scene = build_scene(SceneConfig(bowl="TG", food="granular", position="P1", seed=1))
    sim = FeedingSim(scene)
    before = sim.food_state()
    assert before.in_spoon == 0

    run_scoop(sim, SpoonIK())

    after = sim.food_state()
    tip_height_m = sim.tip_pose()[0][2]
    assert tip_height_m > rim_height_m(scene.bowl) + 0.05, "the spoon did not lift out"
    assert after.in_spoon >= 5, after
    assert after.spilled == 0, after
    assert after.total == before.total
    assert sim.success_score() == 1.0
