"""The scene drawn on the page: only what moved is sent, at the detail asked for."""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import pytest
import viser

from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.teleop.view import FULL_DETAIL, MOVED_M, SceneView, ViewDetail
from collector.teleop.viser_guard import RequestGuard, start_guarded_viser


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    server = start_guarded_viser("127.0.0.1", 0, RequestGuard())
    yield server
    server.stop()


def test_a_still_scene_sends_nothing_and_a_moving_arm_sends_its_links(server) -> None:
    sim = FeedingSim(build_scene(SceneConfig(food_pieces=20)))
    view = SceneView(server, sim.scene, sim.data)
    assert view.update(sim.data) == 0  # as drawn
    targets = sim.joint_targets_rad.copy()
    targets[0] += 0.3  # the shoulder pan: every link from the shoulder on turns
    for _ in range(20):
        sim.step(targets)
    moved = view.update(sim.data)
    assert moved >= 7  # the arm's links and the spoon, plus the food if it settled
    assert view.update(sim.data) == 0  # nothing moved since it was sent


def test_a_nudge_below_the_threshold_waits_until_it_adds_up(server) -> None:
    scene = build_scene(SceneConfig(food_pieces=0))
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    view = SceneView(server, scene, data)
    data.qpos[0] += 1e-4  # at the ~0.3 m reach of the links: well under MOVED_M
    mujoco.mj_kinematics(scene.model, data)
    assert view.update(data) == 0
    data.qpos[0] += 0.01  # now far over it
    mujoco.mj_kinematics(scene.model, data)
    assert view.update(data) > 0
    assert MOVED_M < 1e-3


def test_view_detail_refuses_nonsense() -> None:
    with pytest.raises(ValueError, match="max_faces_per_mesh"):
        ViewDetail(max_faces_per_mesh=2)
    with pytest.raises(ValueError, match="food_sphere_subdivisions"):
        ViewDetail(food_sphere_subdivisions=7)
    assert FULL_DETAIL.max_faces_per_mesh is None and FULL_DETAIL.environment_map
