"""The baseline sees the bowl through a detector: the simulated one is the exact box, and a
detector that misses the bowl at first holds the arm still until it sees it."""

from __future__ import annotations

import numpy as np

from avil_model.evaluation.baseline import BaselinePolicy, SimBowlDetector, box_centroid_on_plane_m
from avil_model.evaluation.rollout import Observation
from collector.recording.types import BoxPx
from collector.sim.bowl_box import bowl_box_px
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from collector.station import StationDescription

SCENE = build_scene(SceneConfig(position="P2", food_pieces=10, seed=3))
STATION = SimStation(FeedingSim(SCENE, settle_s=0.0))
DESCRIPTION = StationDescription.of(STATION)


class LateDetector:
    """Sees no bowl in the first `misses` frames, then the exact box."""

    needs_camera = False

    def __init__(self, misses: int) -> None:
        self.misses, self.calls = misses, 0

    def detect(self, rgb: np.ndarray | None) -> BoxPx | None:
        self.calls += 1
        return None if self.calls <= self.misses else bowl_box_px(SCENE)


def commands(policy: BaselinePolicy, frames: int) -> np.ndarray:
    policy.start(DESCRIPTION, STATION.joint_targets_rad)
    history = np.repeat(STATION.joint_positions_rad[None], 4, axis=0)
    return np.array([policy.act(Observation(f, None, history)).copy() for f in range(frames)])


def test_the_simulated_detector_aims_at_the_bowl() -> None:
    box = SimBowlDetector(STATION).detect(None)
    assert box == bowl_box_px(SCENE)
    goal_xy = box_centroid_on_plane_m(box, DESCRIPTION.camera, DESCRIPTION.T_world_cam, 0.03)
    assert np.linalg.norm(goal_xy - SCENE.bowl_xy_m) < 0.02


def test_a_detector_that_misses_the_bowl_at_first_delays_the_motion() -> None:
    immediate = commands(BaselinePolicy(SimBowlDetector(STATION)), 60)
    delayed = commands(BaselinePolicy(LateDetector(misses=3)), 63)
    np.testing.assert_array_equal(delayed[:3], np.repeat(STATION.joint_targets_rad[None], 3, 0))
    np.testing.assert_array_equal(delayed[3:], immediate)
    assert np.abs(immediate[-1] - immediate[0]).max() > 0.1
