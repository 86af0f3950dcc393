"""The scene camera sees the table, and the exact bowl box matches a segmentation render."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest

from collector.recording.types import box_of_mask
from collector.sim.bowl_box import bowl_box_px
from collector.sim.camera import project_points
from collector.sim.camera_worker import CameraWorker
from collector.sim.conditions import BOWLS, POSITIONS_M
from collector.sim.feeding_sim import FeedingSim
from collector.sim.render import SceneCamera
from collector.sim.scene import build_scene
from collector.sim.scene_config import CameraConfig, SceneConfig


@pytest.mark.parametrize(("bowl", "position"), list(itertools.product(BOWLS, POSITIONS_M)))
def test_ground_truth_box_matches_segmentation(bowl: str, position: str) -> None:
    scene = build_scene(SceneConfig(bowl=bowl, position=position, distractors=True, seed=5))
    sim = FeedingSim(scene, settle_s=0.0)
    with SceneCamera(scene) as camera:
        rgb = camera.render_rgb(sim.data)
        geom_ids = camera.render_geom_ids(sim.data)

    assert rgb.shape == (240, 320, 3)
    assert rgb.std() > 10, "the camera image is blank"
    segmented = box_of_mask(geom_ids == scene.bowl_visual_geom_id)
    assert segmented is not None, "the bowl is not in view"
    assert bowl_box_px(scene).iou(segmented) >= 0.9


def test_intrinsics_project_the_bowl_centre_where_it_is_drawn() -> None:
    config = SceneConfig(camera=CameraConfig(width_px=640, height_px=480), food_pieces=0)
    scene = build_scene(config)
    sim = FeedingSim(scene, settle_s=0.0)
    with SceneCamera(scene) as camera:
        geom_ids = camera.render_geom_ids(sim.data)
    rows, columns = np.nonzero(geom_ids == scene.bowl_visual_geom_id)
    bottom_centre = np.array([*scene.bowl_xy_m, 0.0])
    pixels, depth = project_points(bottom_centre, scene.T_world_cam, scene.intrinsics)
    u, v = pixels[0]
    assert depth[0] > 0
    assert abs(u - (columns.min() + columns.max() + 1) / 2) < 3
    assert rows.min() < v < rows.max() + 1
    assert scene.intrinsics.K[0, 0] == pytest.approx(240 / np.tan(np.deg2rad(42.5) / 2))


def test_camera_worker_renders_the_snapshot_state_in_order() -> None:
    scene = build_scene(SceneConfig(food_pieces=20))
    sim = FeedingSim(scene)
    snapshots = []
    with CameraWorker(scene) as worker:
        for frame_index in range(3):
            worker.submit(frame_index, sim.data)
            snapshots.append(sim.data.qpos.copy())
            target = sim.joint_targets_rad
            target[0] += 0.05
            for _ in range(5):
                sim.step(target)
        frames = worker.drain()

    assert [frame.frame_index for frame in frames] == [0, 1, 2]
    reference = mujoco.MjData(scene.model)
    with SceneCamera(scene) as camera:
        for frame, qpos in zip(frames, snapshots, strict=True):
            np.testing.assert_array_equal(frame.qpos, qpos)
            reference.qpos[:] = qpos
            mujoco.mj_forward(scene.model, reference)
            np.testing.assert_array_equal(frame.rgb, camera.render_rgb(reference))
    assert not np.array_equal(frames[0].rgb, frames[2].rgb)
