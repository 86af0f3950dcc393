"""Samples from labeled recordings: decoded frames, masks, k-step history, m-step actions,
episode split, condition filters and normalization."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from avil_model.config import ConditionFilter, NetworkConfig
from avil_model.data.episodes import Episode, labeler_source, load_episodes
from avil_model.data.samples import (
    MIN_STEP_STD_RAD,
    JointNormalization,
    build_split,
    first_motion_frame,
    split_episodes,
)
from collector.recording.reader import open_recording
from collector.sim.scene_config import SceneConfig
from labeler.preannotate import preannotate_from_ground_truth, verify_frames
from tests.model_helpers import TINY_NETWORK, bowl_box, write_labeled_recordings
from tests.recording_helpers import SCENE, write_episode

FRAMES = 12


@pytest.fixture(scope="module")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("recordings")
    write_labeled_recordings(folder, episodes=4, frames=FRAMES)
    other_scene = SceneConfig(bowl="PS", food="liquid", position="P2")
    write_labeled_recordings(folder, episodes=2, frames=FRAMES, first_episode=4, scene=other_scene)
    return folder


def test_frames_are_cached_resized_and_masks_come_from_the_labeler(recordings: Path) -> None:
    episodes = load_episodes(
        recordings, TINY_NETWORK, ConditionFilter(), labeler_source(False)
    ).episodes
    episode = episodes[0]
    assert episode.images.dtype == torch.uint8
    assert tuple(episode.images.shape) == (FRAMES, 3, 24, 32)
    with open_recording(episode.path) as recording:
        expected = cv2.resize(recording.frame_rgb(5), (32, 24), interpolation=cv2.INTER_AREA)
        np.testing.assert_array_equal(episode.images[5].permute(1, 2, 0).numpy(), expected)
        np.testing.assert_array_equal(episode.joints_rad[5], recording.joints(5))
    assert sorted(episode.masks) == list(range(FRAMES))
    box = bowl_box(0)
    ys, xs = np.nonzero(episode.masks[3])
    assert xs.min() >= box.x_min / 2 - 1 and xs.max() <= box.x_max / 2 + 1
    assert ys.min() >= box.y_min / 2 - 1 and ys.max() <= box.y_max / 2 + 1
    np.testing.assert_allclose(
        episode.boxes_norm[3][0], [box.x_min / 64, box.y_min / 48, box.x_max / 64, box.y_max / 48]
    )


def test_history_pads_episode_starts_and_actions_stop_before_the_end(recordings: Path) -> None:
    episodes = load_episodes(
        recordings, TINY_NETWORK, ConditionFilter(bowls=("TG",)), labeler_source(False)
    ).episodes
    normalization = JointNormalization.fit([e.joints_rad for e in episodes])
    split = build_split(episodes[:2], TINY_NETWORK, normalization)
    per_episode = FRAMES - TINY_NETWORK.future_steps
    assert len(split.sample_frames) == 2 * per_episode
    assert split.history_frames[0].tolist() == [0, 0, 0, 0]
    assert split.history_frames[2].tolist() == [0, 0, 1, 2]
    assert split.history_frames[5].tolist() == [2, 3, 4, 5]
    assert split.action_frames[5].tolist() == [6, 7]
    assert split.action_frames[per_episode - 1].tolist() == [FRAMES - 2, FRAMES - 1]
    second_start = per_episode
    assert split.sample_frames[second_start] == FRAMES
    assert split.history_frames[second_start].tolist() == [FRAMES] * 4
    np.testing.assert_allclose(
        split.joints.numpy(),
        normalization.normalize(np.concatenate([e.joints_rad for e in episodes[:2]])),
        atol=1e-6,
    )


def test_split_is_by_episode_and_normalization_uses_the_training_split(recordings: Path) -> None:
    episodes = load_episodes(
        recordings, TINY_NETWORK, ConditionFilter(), labeler_source(False)
    ).episodes
    train, validation = split_episodes(episodes, 0.34, seed=3)
    assert len(train) + len(validation) == 6 and len(validation) == 2
    assert not {e.path for e in train} & {e.path for e in validation}
    normalization = JointNormalization.fit([e.joints_rad for e in train])
    np.testing.assert_allclose(
        normalization.mean_rad, np.concatenate([e.joints_rad for e in train]).mean(axis=0)
    )
    assert split_episodes(episodes, 0.34, seed=3)[1][0].path == validation[0].path


def test_condition_filters_read_the_scene_config(recordings: Path) -> None:
    only_tg = load_episodes(
        recordings,
        TINY_NETWORK,
        ConditionFilter(bowls=("TG",), foods=("granular",)),
        labeler_source(False),
    ).episodes
    assert [e.scene_config["bowl"] for e in only_tg] == ["TG"] * 4
    only_ps = load_episodes(
        recordings, TINY_NETWORK, ConditionFilter(positions=("P2",)), labeler_source(False)
    ).episodes
    assert [e.path.name for e in only_ps] == ["ep004.mcap", "ep005.mcap"]


def test_verified_only_skips_pre_annotations_that_nobody_verified(tmp_path: Path) -> None:
    folder = tmp_path / "recordings"
    write_labeled_recordings(folder, episodes=1, frames=FRAMES, label=False)
    path = folder / "ep000.mcap"
    preannotate_from_ground_truth(folder, path)
    verify_frames(folder, path, [2, 3])
    verified = load_episodes(folder, TINY_NETWORK, ConditionFilter(), labeler_source(True)).episodes
    everything = load_episodes(
        folder, TINY_NETWORK, ConditionFilter(), labeler_source(False)
    ).episodes
    assert sorted(verified[0].masks) == [2, 3]
    assert len(everything[0].masks) == FRAMES


def test_a_still_start_gives_no_samples_but_its_last_frame() -> None:
    still = np.zeros((5, 6))
    moving = np.linspace(0.0, 0.1, 6)[:, None] * np.ones(6)
    joints_rad = np.concatenate([still, moving])
    assert first_motion_frame(joints_rad) == 5
    assert first_motion_frame(moving) == 0
    assert first_motion_frame(still) == len(still)
    frames = len(joints_rad)
    episode = Episode(
        path=Path("still.mcap"),
        scene_config={},
        images=torch.zeros((frames, 3, 8, 8), dtype=torch.uint8),
        joints_rad=joints_rad,
        masks={},
        boxes_norm={},
    )
    network = NetworkConfig(image_width_px=8, image_height_px=8)
    split = build_split([episode], network, JointNormalization.fit([joints_rad]))
    m = network.future_steps
    assert split.sample_frames.tolist() == list(range(5, frames - m))
    assert split.history_frames[0].tolist() == [2, 3, 4, 5]


def test_normalization_keeps_the_per_frame_motion_for_the_action_head() -> None:
    slow = np.linspace(0.0, 1.0, 101)[:, None] * np.arange(1, 7)
    normalization = JointNormalization.fit([slow, slow + 5.0])
    np.testing.assert_allclose(normalization.step_std_rad, MIN_STEP_STD_RAD)
    fast_then_still = np.concatenate([np.linspace(0.0, 1.0, 11), np.ones(10)])[:, None]
    normalization = JointNormalization.fit([np.repeat(fast_then_still, 6, axis=1)])
    steps = np.diff(fast_then_still[:, 0])
    np.testing.assert_allclose(normalization.step_std_rad, steps.std())
    restored = JointNormalization.from_dict(normalization.to_dict())
    np.testing.assert_allclose(restored.step_scale, normalization.step_scale)


def test_a_recording_that_lost_frames_trains_as_runs_without_the_gap(tmp_path: Path) -> None:
    """Frames 10-14 missing (a damaged chunk recovery dropped): the episode is cut there, so
    no joint history or target spans the gap, and each label stays on its frame."""
    folder = tmp_path / "recordings"
    kept = [*range(10), *range(15, 30)]
    path = write_episode(folder, "gap", kept, scene_config=SCENE.to_dict())
    preannotate_from_ground_truth(folder, path)
    verify_frames(folder, path)
    episodes = load_episodes(folder, TINY_NETWORK, ConditionFilter(), labeler_source(True))
    runs = episodes.episodes
    assert [len(run) for run in runs] == [10, 15]
    with open_recording(path) as recording:
        for run, offset in zip(runs, (0, 10), strict=True):
            for i in range(len(run)):
                np.testing.assert_array_equal(run.joints_rad[i], recording.joints(offset + i))
            assert sorted(run.masks) == list(range(len(run)))
