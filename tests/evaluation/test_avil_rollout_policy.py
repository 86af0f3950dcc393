"""The AVIL rollout policy keeps the servos' lead over the measured joints, within a bound,
on the real arm under gravity, and follows f1's centroid within a rollout."""

from __future__ import annotations

import numpy as np
import torch

from avil_model.config import NetworkConfig
from avil_model.evaluation.avil_rollout_policy import AvilRolloutPolicy
from avil_model.evaluation.rollout import Observation
from avil_model.network.centroid_tracker import CentroidTracker
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from collector.station import StationDescription

FRAMES = 90  # 3 s at the camera rate
IMAGE = np.zeros((48, 64, 3), np.uint8)


class PredictsNoMotion:
    """A trained policy's `predict` that says the joints stay where they are."""

    def predict(
        self, rgb: np.ndarray, joint_history_rad: np.ndarray, tracker: None = None
    ) -> np.ndarray:
        return np.repeat(joint_history_rad[-1:], 2, axis=0)


def hold_for_frames(policy: AvilRolloutPolicy | None) -> np.ndarray:
    """Joint drift (6,) rad after FRAMES frames of commanding `policy`, or, with None, of
    commanding the measured joints themselves."""
    station = SimStation(
        FeedingSim(build_scene(SceneConfig(bowl="TG", food="granular", position="P1")))
    )
    description = StationDescription.of(station)
    start_rad = station.joint_positions_rad
    if policy is not None:
        policy.start(description, station.joint_targets_rad)
    for frame in range(FRAMES):
        measured = station.joint_positions_rad
        history = np.repeat(measured[None], 4, axis=0)
        target = measured if policy is None else policy.act(Observation(frame, IMAGE, history))
        for _ in range(description.ticks_per_frame):
            station.step(target)
    return station.joint_positions_rad - start_rad


def test_predicting_no_motion_holds_the_arm_where_commanding_positions_lets_it_sag() -> None:
    sag_rad = np.abs(hold_for_frames(None)).max()
    drift_rad = np.abs(
        hold_for_frames(AvilRolloutPolicy(PredictsNoMotion(), track_radius=None))
    ).max()
    assert sag_rad > 0.005
    assert drift_rad < 0.1 * sag_rad


def test_the_lead_is_bounded_so_a_held_back_arm_never_winds_up() -> None:
    station = SimStation(
        FeedingSim(build_scene(SceneConfig(bowl="TG", food="granular", position="P1")))
    )
    policy = AvilRolloutPolicy(PredictsNoMotion(), max_lead_rad=0.1, track_radius=None)
    policy.start(StationDescription.of(station), station.joint_targets_rad)
    held_back = station.joint_positions_rad - np.array([0.5, -0.5, 0.05, 0.0, 0.0, 0.0])
    history = np.repeat(held_back[None], 4, axis=0)
    for frame in range(3):
        command = policy.act(Observation(frame, IMAGE, history))
    np.testing.assert_allclose(command - held_back, [0.1, -0.1, 0.05, 0.0, 0.0, 0.0], atol=1e-3)


class CentroidOfScriptedMaps:
    """A trained policy's `predict` whose f1 map is the next of `maps`; it returns the
    tracked centroid as joints 0-1 so the test can read it from the command."""

    config = NetworkConfig(argmax_tolerance=0.01)

    def __init__(self, maps: list[torch.Tensor]) -> None:
        self.maps = iter(maps)

    def predict(
        self, rgb: np.ndarray, joint_history_rad: np.ndarray, tracker: CentroidTracker
    ) -> np.ndarray:
        centroid = tracker(torch.logit(next(self.maps))[None, None])[0].double().numpy()
        return np.concatenate([centroid, np.zeros(4)])[None]


def test_the_policy_tracks_the_centroid_within_a_rollout_and_forgets_it_at_the_next() -> None:
    bowl_lit, prop_brighter = torch.full((10, 10), 0.05), torch.full((10, 10), 0.05)
    bowl_lit[2, 2], bowl_lit[8, 8] = 0.9, 0.6
    prop_brighter[2, 2], prop_brighter[8, 8] = 0.5, 0.8
    policy = AvilRolloutPolicy(
        CentroidOfScriptedMaps([bowl_lit, prop_brighter, prop_brighter]), max_lead_rad=0.0
    )
    history = np.zeros((4, 6))
    description = StationDescription.of(
        SimStation(FeedingSim(build_scene(SceneConfig(bowl="TG", food="granular", position="P1"))))
    )

    policy.start(description, np.zeros(6))
    policy.act(Observation(0, IMAGE, history))
    in_the_scoop = policy.act(Observation(1, IMAGE, history))[:2]
    policy.start(description, np.zeros(6))
    next_rollout = policy.act(Observation(0, IMAGE, history))[:2]

    np.testing.assert_allclose(in_the_scoop, [0.25, 0.25])
    np.testing.assert_allclose(next_rollout, [0.85, 0.85])
