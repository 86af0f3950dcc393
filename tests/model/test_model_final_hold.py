"""Stage 2 without most of the final hold: found on a real scripted demo with the arm's real
kinematics, and cut from a real split."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from avil_model.config import ConditionFilter, NetworkConfig, TrainConfig
from avil_model.data.episodes import Episode, labeler_source, load_episodes
from avil_model.data.final_hold import FINAL_HOLD_RADIUS_M, final_hold_start, sample_end_frames
from avil_model.data.samples import (
    JointNormalization,
    build_split,
    first_motion_frame,
    split_episodes,
)
from avil_model.training import cli
from avil_model.training.distributed import start_processes, stop_processes
from avil_model.training.train import _Run
from collector.expert.scripted_expert import ExpertConfig, record_expert_episode
from collector.recording import contract
from collector.sim.ik import SpoonIK
from collector.sim.scene_config import SceneConfig
from tests.model_helpers import write_labeled_recordings

HOLD_S = 1.0


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Episode:
    folder = tmp_path_factory.mktemp("demo")
    record_expert_episode(SceneConfig(seed=5), folder, "expert", ExpertConfig(hold_s=HOLD_S))
    return load_episodes(folder, NetworkConfig(), ConditionFilter(), lambda *_: {}).episodes[0]


@pytest.fixture(scope="module")
def ik() -> SpoonIK:
    return SpoonIK()


def test_the_final_hold_starts_where_the_expert_ends_its_lift(demo, ik):
    start = final_hold_start(demo.joints_rad, ik)
    sites_m = np.array([ik.site_pose(joints)[0] for joints in demo.joints_rad])
    from_end_m = np.linalg.norm(sites_m - sites_m[-1], axis=1)
    hold_frames = round(HOLD_S * contract.DEFAULT_CAMERA_HZ)

    assert from_end_m[start - 1] > FINAL_HOLD_RADIUS_M
    assert from_end_m[start:].max() <= FINAL_HOLD_RADIUS_M
    # The hold's frames and the lift's last few centimetres, nothing of the scoop before.
    assert hold_frames <= len(demo) - start <= hold_frames + 15
    # Above the rim: the spoon is lifted out when the hold begins.
    assert sites_m[start, 2] > sites_m[:, 2].min() + 0.08


def test_a_still_trajectory_is_all_hold_and_no_frames_none(ik):
    still = np.tile(np.array([0.0, -1.6, 1.6, -1.6, -1.6, 0.0]), (10, 1))
    assert final_hold_start(still, ik) == 0
    assert final_hold_start(np.zeros((0, 6)), ik) == 0


def test_a_split_leaves_out_the_samples_past_each_trajectorys_end(demo, ik):
    network = NetworkConfig()
    normalization = JointNormalization.fit([demo.joints_rad])
    kept = 6
    ends = sample_end_frames([demo.joints_rad, demo.joints_rad], ik, kept)
    whole = build_split([demo, demo], network, normalization)
    cut = build_split([demo, demo], network, normalization, sample_ends=ends)
    first = first_motion_frame(demo.joints_rad)
    end = final_hold_start(demo.joints_rad, ik) + kept

    assert ends == [end, end]
    assert len(cut.sample_frames) == 2 * (end - first)
    assert len(whole.sample_frames) == 2 * (len(demo) - network.future_steps - first)
    assert int(cut.sample_frames[end - first - 1]) == end - 1
    with pytest.raises(ValueError, match="1 sample ends for 2 trajectories"):
        build_split([demo, demo], network, normalization, sample_ends=[end])


def test_avil_train_takes_the_hold_kept_and_refuses_a_negative_one(
    demo, tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    command = [str(demo.path.parent), "--output", str(tmp_path / "run")]
    assert cli.parse_config(command).stage2_hold_kept_s is None
    assert cli.parse_config([*command, "--stage2-hold-kept-s", "0.5"]).stage2_hold_kept_s == 0.5
    with pytest.raises(SystemExit) as exit_info:
        cli.parse_config([*command, "--stage2-hold-kept-s", "-1"])
    assert exit_info.value.code == 2
    assert "stage2_hold_kept_s must be >= 0" in capsys.readouterr().err
    with pytest.raises(ValueError, match="stage2_hold_kept_s"):
        TrainConfig(recordings=demo.path.parent, stage2_hold_kept_s=-0.1)


def test_a_training_run_cuts_both_splits_at_the_hold_kept(tmp_path: Path):
    recordings = tmp_path / "recordings"
    write_labeled_recordings(recordings, episodes=4, frames=24)
    config = TrainConfig(
        recordings=recordings,
        output=tmp_path / "run",
        network=NetworkConfig(image_width_px=32, image_height_px=24, conv_widths=(8, 8, 8, 8)),
        validation_fraction=0.25,
        device="cpu",
        threads=1,
    )
    processes = start_processes("cpu", 1)
    try:
        whole = _Run(config, labeler_source(False), processes)
        cut = _Run(
            dataclasses.replace(config, stage2_hold_kept_s=0.1), labeler_source(False), processes
        )
    finally:
        stop_processes(processes)
    ik, kept_frames = SpoonIK(), round(0.1 * contract.DEFAULT_CAMERA_HZ)
    m = config.network.future_steps
    episodes = load_episodes(recordings, config.network, ConditionFilter(), labeler_source(False))
    for split, part in zip(
        (cut.train, cut.validation),
        split_episodes(episodes.episodes, config.validation_fraction, config.seed),
        strict=True,
    ):
        expected = sum(
            min(final_hold_start(episode.joints_rad, ik) + kept_frames, len(episode) - m)
            - first_motion_frame(episode.joints_rad)
            for episode in part
        )
        assert len(split.sample_frames) == expected
    assert len(cut.train.sample_frames) < len(whole.train.sample_frames)
