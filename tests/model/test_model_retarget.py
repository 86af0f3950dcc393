"""Retargeting demonstrations to virtual bowls: a real scripted demo, the arm's real
kinematics, and the moved demo replayed in the real physics."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import torch

from avil_model.config import ConditionFilter, NetworkConfig
from avil_model.data.centroid_anchor import anchored_offsets
from avil_model.data.episodes import Episode, load_episodes
from avil_model.data.retarget import (
    RetargetConfig,
    approach_shares,
    retarget_episodes,
    retarget_joints,
)
from avil_model.data.samples import (
    JointNormalization,
    RetargetedEpisode,
    build_split,
    first_motion_frame,
)
from avil_model.data.training_camera import TrainingCamera
from avil_model.training import cli
from collector.expert.scripted_expert import ExpertConfig, record_expert_episode
from collector.recording import contract
from collector.sim.camera import T_world_optical, project_points
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.table_region import TableRegion
from tests.model_helpers import write_labeled_recordings

RIM_RADIUS_M = 0.07  # TG's
FRAME_S = 1 / contract.DEFAULT_CAMERA_HZ
TICKS = round(contract.DEFAULT_CONTROL_HZ / contract.DEFAULT_CAMERA_HZ)
TOLERANCE_M = 0.005
MAX_SPEED_RAD_S = 2.5


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[Episode, TrainingCamera]:
    folder = tmp_path_factory.mktemp("demo")
    record_expert_episode(SceneConfig(seed=3), folder, "expert", ExpertConfig(hold_s=1.0))
    loaded = load_episodes(folder, NetworkConfig(), ConditionFilter(), lambda *_: {})
    return loaded.episodes[0], loaded.camera


@pytest.fixture(scope="module")
def ik() -> SpoonIK:
    return SpoonIK()


def bowl_of(episode: Episode) -> np.ndarray:
    return np.asarray(episode.scene_config[contract.SCENE_KEY_PLACED_BOWL_XY])


def polar(radius_m: float, bearing_rad: float) -> np.ndarray:
    return radius_m * np.array([math.cos(bearing_rad), math.sin(bearing_rad)])


def moved(episode: Episode, ik: SpoonIK, target_xy_m: np.ndarray) -> np.ndarray | None:
    shares = approach_shares(episode.joints_rad, ik, bowl_of(episode), RIM_RADIUS_M)
    return retarget_joints(
        episode.joints_rad, ik, bowl_of(episode), target_xy_m, shares, FRAME_S, TICKS,
        TOLERANCE_M, MAX_SPEED_RAD_S,
    )  # fmt: skip


def test_the_share_of_the_move_is_0_at_rest_grows_on_the_approach_and_is_1_over_the_rim(demo, ik):
    episode, _ = demo
    shares = approach_shares(episode.joints_rad, ik, bowl_of(episode), RIM_RADIUS_M)
    over_rim = [
        np.linalg.norm(ik.site_pose(joints)[0][:2] - bowl_of(episode)) <= RIM_RADIUS_M
        for joints in episode.joints_rad
    ]

    assert np.all(shares[: first_motion_frame(episode.joints_rad) + 1] == 0.0)
    assert np.all(np.diff(shares) >= 0.0)
    assert np.any((shares > 0.1) & (shares < 0.9))
    assert np.all(shares[np.argmax(over_rim) :] == 1.0)


def test_a_turn_about_the_base_moves_the_spoon_by_that_turn_once_over_the_bowl(demo, ik):
    episode, _ = demo
    bowl = bowl_of(episode)
    radius_m, bearing_rad = np.hypot(*bowl), math.atan2(bowl[1], bowl[0])
    turned = moved(episode, ik, polar(radius_m, bearing_rad + 0.4))
    assert turned is not None
    shares = approach_shares(episode.joints_rad, ik, bowl, RIM_RADIUS_M)
    rotation = np.array(
        [[math.cos(0.4), -math.sin(0.4), 0], [math.sin(0.4), math.cos(0.4), 0], [0, 0, 1]]
    )

    np.testing.assert_array_equal(turned[shares == 0.0], episode.joints_rad[shares == 0.0])
    for original, retargeted in zip(
        episode.joints_rad[shares == 1.0], turned[shares == 1.0], strict=True
    ):
        original_m, original_rotation = ik.site_pose(original)
        moved_m, moved_rotation = ik.site_pose(retargeted)
        np.testing.assert_allclose(moved_m, rotation @ original_m, atol=TOLERANCE_M)
        np.testing.assert_allclose(moved_rotation, rotation @ original_rotation, atol=0.05)


def test_a_move_outwards_carries_the_scoop_out_along_the_bowls_bearing(demo, ik):
    episode, _ = demo
    bowl = bowl_of(episode)
    outward = bowl / np.linalg.norm(bowl)
    further = moved(episode, ik, bowl + 0.06 * outward)
    assert further is not None
    shares = approach_shares(episode.joints_rad, ik, bowl, RIM_RADIUS_M)

    for original, retargeted in zip(
        episode.joints_rad[shares == 1.0], further[shares == 1.0], strict=True
    ):
        original_m, original_rotation = ik.site_pose(original)
        moved_m, moved_rotation = ik.site_pose(retargeted)
        np.testing.assert_allclose(moved_m[:2] - original_m[:2], 0.06 * outward, atol=TOLERANCE_M)
        assert abs(moved_m[2] - original_m[2]) <= TOLERANCE_M
        np.testing.assert_allclose(moved_rotation, original_rotation, atol=0.05)


def test_a_bowl_beyond_the_arms_reach_gives_no_retarget(demo, ik):
    episode, _ = demo
    bowl = bowl_of(episode)

    assert moved(episode, ik, bowl / np.linalg.norm(bowl) * 1.1) is None


def test_the_retargeted_demo_scoops_its_virtual_bowl_in_the_physics(demo, ik):
    episode, _ = demo
    bowl = bowl_of(episode)
    radius_m, bearing_rad = np.hypot(*bowl), math.atan2(bowl[1], bowl[0])
    target = polar(radius_m - 0.08, bearing_rad - 0.5)
    joints = moved(episode, ik, target)
    assert joints is not None
    scene = SceneConfig.from_dict(episode.scene_config)

    def replayed_score(trajectory: np.ndarray, bowl_xy_m: np.ndarray) -> float:
        sim = FeedingSim(build_scene(scene.with_bowl_at(tuple(bowl_xy_m))))
        sim.follow(trajectory, TICKS)
        sim.hold(1.0)
        return sim.success_score()

    assert replayed_score(joints, target) > 0.0
    # The recorded joints at the virtual bowl's place miss it: the move is what scoops.
    assert replayed_score(episode.joints_rad, target) == 0.0


def test_retargets_land_in_the_region_with_their_bowls_projected_into_the_image(demo):
    episode, camera = demo
    region = TableRegion((0.40, 0.60), (30.0, 150.0))
    retargeted = retarget_episodes([episode], camera, RetargetConfig(4, region, seed=1))
    assert retargeted
    scene = SceneConfig.from_dict(episode.scene_config)
    T_world_cam = T_world_optical(scene.camera)
    size_px = np.array([camera.intrinsics.width_px, camera.intrinsics.height_px])

    def bowl_norm(xy_m: np.ndarray) -> np.ndarray:
        point = np.array([xy_m[0], xy_m[1], 0.03])
        return project_points(point, T_world_cam, camera.intrinsics)[0][0] / size_px

    for virtual in retargeted:
        assert virtual.source_index == 0 and region.contains(virtual.bowl_xy_m)[0]
        assert virtual.joints_rad.shape == episode.joints_rad.shape
        np.testing.assert_allclose(virtual.bowl_image_norm, bowl_norm(virtual.bowl_xy_m))
        np.testing.assert_allclose(virtual.source_image_norm, bowl_norm(bowl_of(episode)))


def test_with_a_nearest_margin_a_demo_reaches_only_the_bowls_nearest_its_own(demo):
    episode, camera = demo
    # A second demo whose bowl stood to the robot's left (its joints never come over it, so
    # it gives no retargets of its own; its bowl only splits the region).
    left_xy_m = [-0.35, 0.40]
    left = dataclasses.replace(
        episode,
        scene_config={**episode.scene_config, contract.SCENE_KEY_PLACED_BOWL_XY: left_xy_m},
    )
    region = TableRegion((0.35, 0.60), (60.0, 150.0))
    margin_m = 0.02

    def own_side(config: RetargetConfig) -> list[bool]:
        retargeted = retarget_episodes([episode, left], camera, config)
        assert retargeted and {virtual.source_index for virtual in retargeted} == {0}
        return [
            np.linalg.norm(virtual.bowl_xy_m - bowl_of(episode))
            <= np.linalg.norm(virtual.bowl_xy_m - left_xy_m) + margin_m
            for virtual in retargeted
        ]

    assert all(own_side(RetargetConfig(6, region, nearest_margin_m=margin_m, seed=2)))
    assert not all(own_side(RetargetConfig(6, region, seed=2)))


def placed(episode: Episode, source: int, source_norm, bowl_norm) -> RetargetedEpisode:
    """A retargeted episode of `source` with these projected bowls (its joints the demo's)."""
    return RetargetedEpisode(
        source, np.zeros(2), episode.joints_rad, np.array(bowl_norm), np.array(source_norm)
    )


def test_a_split_takes_retargeted_frames_centroids_from_their_source_images(demo):
    episode, _ = demo
    retargeted = [
        placed(episode, 1, (0.5, 0.5), (0.3, 0.6)),
        placed(episode, 0, (0.5, 0.5), (0.7, 0.4)),
    ]
    network = NetworkConfig()
    normalization = JointNormalization.fit([episode.joints_rad])
    plain = build_split([episode, episode], network, normalization)
    split = build_split([episode, episode], network, normalization, retargeted)
    frames = len(episode)

    assert len(split.images) == len(plain.images) == 2 * frames
    assert len(split.joints) == 4 * frames and len(split.sample_frames) == 2 * len(
        plain.sample_frames
    )
    np.testing.assert_array_equal(split.first_images, [0, frames])
    np.testing.assert_array_equal(split.centroid_frames[: 2 * frames], np.arange(2 * frames))
    np.testing.assert_array_equal(split.retarget_rows[: 2 * frames], -1)
    for row, virtual in enumerate(retargeted):
        rows = slice((2 + row) * frames, (3 + row) * frames)
        source = np.arange(frames) + virtual.source_index * frames
        np.testing.assert_array_equal(split.centroid_frames[rows], source)
        np.testing.assert_array_equal(split.retarget_rows[rows], row)


def test_the_anchor_moves_a_retarget_to_where_f1_saw_a_recorded_bowl_there(demo):
    episode, _ = demo
    frames = len(episode)
    # Two recorded episodes whose bowls project to (0.3, 0.5) and (0.7, 0.5); f1's centroid
    # sat 0.02 above the first, 0.01 right of the second.
    near, far = (
        placed(episode, 0, (0.3, 0.5), (0.7, 0.5)),
        placed(episode, 1, (0.7, 0.5), (0.5, 0.5)),
    )
    split = build_split(
        [episode, episode],
        NetworkConfig(),
        JointNormalization.fit([episode.joints_rad]),
        [near, far],
    )
    image_centroids = torch.zeros((2 * frames, 2))
    image_centroids[0] = torch.tensor([0.3, 0.48])
    image_centroids[frames] = torch.tensor([0.71, 0.5])
    offsets = anchored_offsets(image_centroids, split)

    assert not offsets[: 2 * frames].any()
    # To the second bowl's place: its centroid there minus the first's, not the projected 0.4.
    np.testing.assert_allclose(offsets[2 * frames], [0.41, 0.02], atol=2e-3)
    # Half way, the offsets blend: (0.5 + 0.005, 0.5 - 0.01) - (0.71, 0.5).
    np.testing.assert_allclose(offsets[3 * frames], [-0.205, -0.01], atol=2e-3)
    assert torch.equal(offsets[2 * frames : 3 * frames], offsets[2 * frames].expand(frames, 2))


def test_avil_train_refuses_a_negative_count_and_a_region_out_of_reach_in_one_line(
    demo, tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    episode, _ = demo
    command = [str(episode.path.parent), "--output", str(tmp_path / "run"), "--device", "cpu"]
    with pytest.raises(SystemExit) as exit_info:
        cli.parse_config([*command, "--stage2-retargets", "-1"])
    assert exit_info.value.code == 2
    assert "stage2_retargets must be >= 0" in capsys.readouterr().err

    far = ["--stage2-retargets", "2", "--stage2-retarget-radius-m", "0.5", "0.9"]
    assert cli.main([*command, *far]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1
    assert "--stage2-retarget-radius-m" in error and "leaves the reachable table" in error


def test_recordings_that_do_not_say_where_the_bowl_stood_are_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    recordings = tmp_path / "recordings"
    write_labeled_recordings(recordings, episodes=3, frames=12)
    command = [str(recordings), "--output", str(tmp_path / "run"), "--device", "cpu"]

    assert cli.main([*command, "--resolution", "32x24", "--stage2-retargets", "2"]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1
    assert ".mcap" in error and contract.SCENE_KEY_PLACED_BOWL_XY in error
