"""P2 is where a straight move from the start pose hits the rim; P1 and P3 are clear."""

from __future__ import annotations

import numpy as np
import pytest

from collector.sim.bowl import floor_thickness_m
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig


def _straight_move_touches_bowl(position: str, ik: SpoonIK) -> bool:
    """Move the cup in a straight line, start orientation kept, to 2 cm above the bowl floor
    at its centre, as a detector-plus-handcrafted-motion baseline does."""
    scene = build_scene(SceneConfig(bowl="TG", position=position, food_pieces=0))
    sim = FeedingSim(scene, settle_s=0.0)
    start_pos, start_rot = ik.site_pose(sim.joint_targets_rad)
    goal = np.array([*scene.bowl_xy_m, floor_thickness_m(scene.bowl) + 0.02])
    q_target = sim.joint_targets_rad
    ticks = 180
    touched = False
    for tick in range(ticks + 30):
        fraction = min(1.0, (tick + 1) / ticks)
        target = start_pos + (goal - start_pos) * fraction
        q_target = ik.solve(q_target, target, start_rot, sim.control_period_s)
        sim.step(q_target)
        touched |= sim.spoon_or_arm_touches_bowl()
    return touched


@pytest.mark.parametrize(("position", "hits_rim"), [("P1", False), ("P2", True), ("P3", False)])
def test_straight_move_hits_the_rim_only_at_p2(position: str, hits_rim: bool) -> None:
    assert _straight_move_touches_bowl(position, SpoonIK()) is hits_rim
