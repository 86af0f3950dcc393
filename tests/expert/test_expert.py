"""The scripted expert and `avil-demos`: real scenes, real physics, real recordings."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from collector.expert.cli import main
from collector.expert.demos import SUMMARY_FILE, DemosConfig, make_demos
from collector.expert.scoop import HandTremor
from collector.expert.scripted_expert import (
    EXPERT_OPERATOR,
    ExpertConfig,
    ScoopRanges,
    record_expert_episode,
    sample_scoop_params,
)
from collector.recording import contract
from collector.recording.reader import open_recording
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from collector.sim.scene_config import SceneConfig
from tests.recording_helpers import gradient_rgb, ground_truth, writer_config

SHORT = ExpertConfig(still_s=0.2, hold_s=1.0)


def test_expert_episode_verifies_and_acquires_food_on_tg_granular(tmp_path):
    episode = record_expert_episode(SceneConfig(seed=3), tmp_path, "expert", SHORT)

    assert episode.path == contract.recording_path(tmp_path, "expert")
    assert verify_recording(episode.path).problems == ()
    assert episode.outcome.score > 0 and episode.food_state.in_spoon >= 1
    with open_recording(episode.path) as recording:
        assert recording.metadata.info.operator == EXPERT_OPERATOR
        assert recording.metadata.outcome.score == episode.outcome.score
        assert recording.scene_config["seed"] == 3
        assert len(recording) == episode.frame_count
        still_frames = round(SHORT.still_s * recording.camera_hz)
        joints = np.stack([recording.joints(index) for index in range(len(recording))])
        assert recording.food_state(len(recording) - 1).in_spoon >= 1
    # Still at the start, then moving, never jumping (the IK speed limit is 2 rad/s).
    assert np.abs(joints[: still_frames + 1] - joints[0]).max() < 1e-3
    assert np.abs(joints[-1] - joints[0]).max() > 0.2
    assert np.abs(np.diff(joints, axis=0)).max() < 2.5 / recording.camera_hz


def test_per_episode_variation_is_deterministic_within_its_ranges():
    ranges = ScoopRanges()
    first, again = sample_scoop_params(11, ranges, 1.5), sample_scoop_params(11, ranges, 1.5)
    others = [sample_scoop_params(seed, ranges, 1.5) for seed in range(12, 16)]

    assert first == again and first.hold_s == 1.5
    assert all(other != first for other in others)
    for params in (first, *others):
        for field in dataclasses.fields(ranges):
            low, high = getattr(ranges, field.name)
            assert low <= getattr(params, field.name) <= high, field.name
    assert len({params.lateral_offset_m for params in others}) == len(others)


def test_hand_tremor_starts_at_zero_and_stays_within_its_amplitude():
    tremor = HandTremor(0.002, seed=4)
    times_s = np.arange(0.0, 8.0, 1 / 60)
    offsets = np.stack([tremor.offset_m(time_s) for time_s in times_s])

    assert np.all(offsets[0] == 0.0)
    assert np.abs(offsets).max() <= 0.002 and np.abs(offsets).max() > 0.0005
    assert np.abs(np.diff(offsets, axis=0)).max() < 0.0005  # smooth: under 3 cm/s
    assert not np.allclose(HandTremor(0.002, seed=5).offset_m(3.0), tremor.offset_m(3.0))


def test_episodes_spread_over_the_condition_grid_with_their_own_seeds(tmp_path):
    config = DemosConfig(
        folder=tmp_path, episodes=7, positions=("P1", "P3"), distractors="both", seed=20
    )
    planned = config.planned_episodes()

    labels = [condition.label for condition, _, _ in planned]
    assert labels[:4] == [
        "TG/granular/P1",
        "TG/granular/P1/distractors",
        "TG/granular/P3",
        "TG/granular/P3/distractors",
    ]
    assert labels[4:] == labels[:3]
    assert [scene.seed for _, scene, _ in planned] == list(range(20, 27))
    assert [scene.distractors for _, scene, _ in planned][:2] == [False, True]
    assert len({name for _, _, name in planned}) == 7


def test_a_name_that_exists_is_refused_before_any_episode_is_made(tmp_path):
    config = DemosConfig(folder=tmp_path, episodes=3)
    _, _, second_name = config.planned_episodes()[1]
    contract.recording_path(tmp_path, second_name).write_bytes(b"")

    with pytest.raises(FileExistsError, match="choose another seed"):
        make_demos(config, progress=False)
    assert sorted(path.name for path in tmp_path.iterdir()) == [f"{second_name}.mcap"]


def test_cli_recovers_then_makes_episodes_and_writes_the_summary(tmp_path, capsys):
    with EpisodeWriter(writer_config(tmp_path, "crashed")) as writer:
        for index in range(40):
            writer.write_frame(index, rgb=gradient_rgb(index), **ground_truth(index))
        crashed_bytes = writer.partial_path.read_bytes()
    contract.recording_path(tmp_path, "crashed").unlink()
    contract.partial_path(tmp_path, "crashed").write_bytes(crashed_bytes)

    arguments = ["--episodes", "2", "--positions", "P1", "P2", "--seed", "5", "--quiet"]
    code = main([str(tmp_path), *arguments, "--still-s", "0.1", "--hold-s", "0.5"])

    assert code == 0
    summary = json.loads((tmp_path / SUMMARY_FILE).read_text())
    assert summary["recovered_partial_files"] == ["crashed.partial.mcap"]
    assert contract.recording_path(tmp_path, "crashed").exists()
    assert summary["episodes_made"] == 2
    assert [episode["condition"] for episode in summary["episodes"]] == [
        "TG/granular/P1",
        "TG/granular/P2",
    ]
    for label in ("TG/granular/P1", "TG/granular/P2"):
        distribution = summary["by_condition"][label]
        assert distribution["episodes"] == 1 and sum(distribution["score_counts"].values()) == 1
    for episode in summary["episodes"]:
        path = tmp_path / episode["file"]
        assert verify_recording(path).problems == ()
        with open_recording(path) as recording:
            assert recording.metadata.outcome.score == episode["score"]
    overall = summary["overall"]
    assert overall["mean_in_spoon"] == np.mean(
        [episode["food_state"]["in_spoon"] for episode in summary["episodes"]]
    )
    out = capsys.readouterr().out
    assert "TG/granular/P2" in out and SUMMARY_FILE in out and "recovered 1" in out


@pytest.mark.parametrize(
    ("arguments", "expected"),
    [
        (["--bowls", "TG", "XL"], "unknown bowl 'XL'; valid: TG, PS, PM, PL"),
        (["--foods", "soup"], "unknown food 'soup'; valid: granular, liquid, semi-solid"),
        (["--positions", "P4"], "unknown position 'P4'; valid: P1, P2, P3"),
        (["--distractors", "maybe"], "valid: off, on, both"),
    ],
)
def test_cli_names_the_valid_conditions_for_an_unknown_one(tmp_path, capsys, arguments, expected):
    folder = tmp_path / "recordings"
    code = main([str(folder), *arguments])

    assert code == 2
    error = capsys.readouterr().err
    assert expected in error and len(error.strip().splitlines()) == 1
    assert not folder.exists()


def test_pushes_knock_the_arm_off_its_path_and_the_expert_brings_it_back(tmp_path):
    """DART-style pushes: seeded, so the same episode twice is the same; the recorded arm
    leaves the unpushed path by about the push's effect and does not drift away from it."""

    def joints(push_rad: float, name: str) -> np.ndarray:
        config = dataclasses.replace(SHORT, push_rad=push_rad)
        episode = record_expert_episode(SceneConfig(seed=4), tmp_path, name, config)
        with open_recording(episode.path) as recording:
            return np.array([recording.joints(i) for i in range(len(recording))])

    clean, pushed, again = joints(0.0, "clean"), joints(0.04, "pushed"), joints(0.04, "again")
    np.testing.assert_array_equal(pushed, again)
    deviation_rad = np.abs(pushed - clean).max(axis=1)
    assert deviation_rad.mean() > 0.003
    assert deviation_rad[-30:].max() < 0.05
