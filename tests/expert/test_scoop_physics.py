"""The physics can scoop: a scripted scoop lifts granular food out of the TG bowl at P1."""

from __future__ import annotations

from collector.expert.scoop import run_scoop
from collector.sim.bowl import rim_height_m
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation


def test_scripted_scoop_lifts_granular_food_from_tg_at_p1() -> None:
    scene = build_scene(SceneConfig(bowl="TG", food="granular", position="P1", seed=1))
    station = SimStation(FeedingSim(scene))
    before = station.ground_truth().food_state
    assert before.in_spoon == 0

    run_scoop(station, scene, SpoonIK())

    truth = station.ground_truth()
    after = truth.food_state
    assert truth.spoon_tip.position_m[2] > rim_height_m(scene.bowl) + 0.05, "no lift out"
    assert after.in_spoon >= 5, after
    assert after.spilled == 0, after
    assert after.total == before.total
    assert truth.success_score == 1.0
