"""Stage 2 without a teleoperator's pauses: a pause put into a real scripted demo is found
and left out, and a split over the paused demo is the demo's own."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from avil_model.config import ConditionFilter, NetworkConfig, TrainConfig
from avil_model.data.episodes import Episode, LoadedEpisodes, load_episodes
from avil_model.data.pause_cut import paced_frames
from avil_model.data.samples import JointNormalization, build_split, first_motion_frame
from avil_model.data.training_camera import TrainingCamera
from avil_model.training import cli
from avil_model.training.train import _timelines
from collector.expert.scripted_expert import ExpertConfig, record_expert_episode
from collector.recording import contract
from collector.sim.scene_config import SceneConfig

PAUSE_SPEED_RAD_S = 0.05
MIN_STEP_RAD = PAUSE_SPEED_RAD_S / contract.DEFAULT_CAMERA_HZ
PAUSE_FRAMES = 12


@pytest.fixture(scope="module")
def loaded(tmp_path_factory: pytest.TempPathFactory) -> LoadedEpisodes:
    folder = tmp_path_factory.mktemp("demo")
    record_expert_episode(SceneConfig(seed=3), folder, "expert", ExpertConfig(hold_s=0.5))
    return load_episodes(folder, NetworkConfig(), ConditionFilter(), lambda *_: {})


@pytest.fixture(scope="module")
def demo(loaded: LoadedEpisodes) -> Episode:
    return loaded.episodes[0]


@pytest.fixture(scope="module")
def camera(loaded: LoadedEpisodes) -> TrainingCamera:
    return loaded.camera


def paused(demo: Episode, at: int) -> Episode:
    """`demo` with the arm resting at frame `at` for `PAUSE_FRAMES` more frames (with a
    tremor far below the pause speed), as a person resting between two moves."""
    rest = demo.joints_rad[at] + np.random.default_rng(0).normal(0, 1e-5, (PAUSE_FRAMES, 6))
    joints_rad = np.concatenate([demo.joints_rad[: at + 1], rest, demo.joints_rad[at + 1 :]])
    frames = np.r_[: at + 1, [at] * PAUSE_FRAMES, at + 1 : len(demo)]
    return dataclasses.replace(demo, joints_rad=joints_rad, images=demo.images[frames])


def test_the_expert_never_pauses_and_a_pause_in_its_demo_is_left_out(demo):
    at = len(demo) // 2
    with_pause = paused(demo, at)
    kept = paced_frames(with_pause.joints_rad, MIN_STEP_RAD)

    np.testing.assert_array_equal(paced_frames(demo.joints_rad, MIN_STEP_RAD), np.arange(len(demo)))
    assert len(with_pause) - len(kept) == PAUSE_FRAMES
    # What is kept is the demo: the frames before the rest, its last frame, the frames after.
    np.testing.assert_allclose(with_pause.joints_rad[kept], demo.joints_rad, atol=1e-4)
    # The settle before the first motion and the final hold stay.
    first = first_motion_frame(demo.joints_rad)
    assert first > 0 and set(range(first + 1)) <= set(kept)
    assert kept[-1] == len(with_pause) - 1


def test_a_split_over_the_kept_frames_has_the_demos_own_samples(demo):
    with_pause = paused(demo, len(demo) // 2)
    network = NetworkConfig()
    normalization = JointNormalization.fit([demo.joints_rad])
    own = build_split([demo], network, normalization)
    plain = build_split([with_pause], network, normalization)
    cut = build_split(
        [with_pause],
        network,
        normalization,
        timelines=[paced_frames(with_pause.joints_rad, MIN_STEP_RAD)],
    )

    assert len(plain.sample_frames) == len(own.sample_frames) + PAUSE_FRAMES
    assert len(cut.sample_frames) == len(own.sample_frames)
    for field in ("sample_frames", "history_frames", "action_frames"):
        np.testing.assert_allclose(
            cut.joints[getattr(cut, field)], own.joints[getattr(own, field)], atol=1e-3
        )
    with pytest.raises(ValueError, match="2 timelines for 1 trajectories"):
        build_split([demo], network, normalization, timelines=[np.arange(len(demo))] * 2)


def test_avil_train_takes_the_pause_speed_and_refuses_zero(
    demo, tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    command = [str(demo.path.parent), "--output", str(tmp_path / "run")]
    assert cli.parse_config(command).stage2_pause_speed_rad_s is None
    option = ["--stage2-pause-speed-rad-s", "0.05"]
    assert cli.parse_config([*command, *option]).stage2_pause_speed_rad_s == 0.05
    with pytest.raises(SystemExit) as exit_info:
        cli.parse_config([*command, "--stage2-pause-speed-rad-s", "0"])
    assert exit_info.value.code == 2
    error = capsys.readouterr().err.strip()
    assert "stage2_pause_speed_rad_s must be > 0" in error and "Traceback" not in error


def test_a_training_run_takes_the_pause_speed_per_second_at_the_recordings_camera_rate(
    demo, camera
):
    with_pause = paused(demo, len(demo) // 2)
    config = TrainConfig(recordings=demo.path.parent, stage2_pause_speed_rad_s=PAUSE_SPEED_RAD_S)
    timelines = _timelines(config, [with_pause.joints_rad, demo.joints_rad], camera)

    assert camera.camera_hz == contract.DEFAULT_CAMERA_HZ
    np.testing.assert_array_equal(timelines[0], paced_frames(with_pause.joints_rad, MIN_STEP_RAD))
    np.testing.assert_array_equal(timelines[1], np.arange(len(demo)))
    assert (
        _timelines(dataclasses.replace(config, stage2_pause_speed_rad_s=None), [], camera) is None
    )
