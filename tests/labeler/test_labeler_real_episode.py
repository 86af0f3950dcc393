"""A real simulated episode arrives pre-annotated, and its masks cover the rendered bowl."""

from __future__ import annotations

from pathlib import Path

from collector.capture.episode_recorder import EpisodeRecorder, RecorderConfig
from collector.sim.feeding_sim import FeedingSim
from collector.sim.render import SceneCamera
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from labeler.masks import frame_masks
from labeler.preannotate import preannotate_from_ground_truth, verify_frames

CONTROL_TICKS = 20  # 10 camera frames at 30 Hz


def test_real_episode_masks_cover_the_segmented_bowl(tmp_path: Path) -> None:
    scene = build_scene(SceneConfig(bowl="PM", position="P1", food_pieces=20, seed=3))
    sim = FeedingSim(scene, settle_s=0.0)
    with SimStation(sim) as station:
        recorder = EpisodeRecorder(station, RecorderConfig(tmp_path, "real", "expert:test"))
        recorder.after_tick()
        for _tick in range(CONTROL_TICKS):
            station.step(station.joint_targets_rad)
            recorder.after_tick()
        path = recorder.finish()
    with SceneCamera(scene) as camera:
        bowl_pixels = camera.render_geom_ids(sim.data) == scene.bowl_visual_geom_id

    assert preannotate_from_ground_truth(tmp_path, path) == CONTROL_TICKS // 2 + 1
    assert verify_frames(tmp_path, path) == CONTROL_TICKS // 2 + 1
    masks = frame_masks(tmp_path, path, verified_only=True)
    assert len(masks) == CONTROL_TICKS // 2 + 1
    for mask in masks.values():
        assert mask.shape == bowl_pixels.shape
        covered = (mask.astype(bool) & bowl_pixels).sum() / bowl_pixels.sum()
        assert covered >= 0.99
        assert mask.sum() < 1.6 * bowl_pixels.sum()  # a box around the bowl, not the image
