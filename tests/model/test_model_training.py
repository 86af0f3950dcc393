"""Both stages end to end from the `avil-train` command on synthetic labeled recordings:
f1 learns to put its centroid in the bowl box of held-out episodes, stage 2 lowers the
action loss, and the run folder holds everything the policy API and people need."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from avil_model.checkpoint import FORMAT_VERSION, read_model
from avil_model.network.predictor import load_predictor
from avil_model.training import cli
from collector.recording.reader import open_recording
from tests.model_helpers import write_labeled_recordings

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


OPTIONS = [
    "--resolution", "32x24", "--widths", "8,8,8,8",
    "--stage1-lr", "1e-2", "--stage2-lr", "1e-3",
    "--validation-fraction", "0.25", "--device", "cpu", "--threads", "1",
    "--bowl", "TG", "--food", "granular",
]  # fmt: skip


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("training")
    recordings = root / "recordings"
    write_labeled_recordings(recordings, episodes=8, frames=24)
    output = root / "run"
    stages = ["--stage1-epochs", "12", "--stage2-epochs", "8"]
    code = cli.main([str(recordings), "--output", str(output), *stages, *OPTIONS])
    assert code == 0
    return recordings, output


def metric_rows(output: Path) -> list[dict[str, str]]:
    with open(output / "metrics.csv") as stream:
        return list(csv.DictReader(stream))


def test_stage1_centroid_falls_in_the_box_on_held_out_episodes(run: tuple[Path, Path]) -> None:
    recordings, output = run
    policy = load_predictor(output / "checkpoint")
    _, sidecar = read_model(output / "checkpoint")
    held_out = sidecar["episodes"]["validation"]
    assert held_out and not set(held_out) & set(sidecar["episodes"]["train"])
    inside = []
    for name in held_out:
        with open_recording(recordings / name) as recording:
            for index in range(len(recording)):
                x, y = policy.attention(recording.frame_rgb(index)).centroid_xy
                box = recording.bowl_box(index)
                inside.append(box.x_min <= x * 64 < box.x_max and box.y_min <= y * 48 < box.y_max)
    assert len(inside) == 48
    assert np.mean(inside) >= 0.9
    quality = json.loads((output / "attention_quality.json").read_text())
    assert quality["centroid_in_box"] >= 0.9 and quality["mask_iou"] > 0.5


def test_stage1_bce_falls_and_stage2_lowers_the_action_loss(run: tuple[Path, Path]) -> None:
    rows = metric_rows(run[1])
    for stage in ("1", "2"):
        stage_rows = [row for row in rows if row["stage"] == stage]
        assert [int(row["epoch"]) for row in stage_rows] == list(range(13 if stage == "1" else 9))
        first, last = float(stage_rows[0]["val_loss"]), float(stage_rows[-1]["val_loss"])
        assert last < (0.5 if stage == "1" else 0.8) * first
    stage2 = [row for row in rows if row["stage"] == "2"]
    assert float(stage2[-1]["val_action_rmse_rad"]) < float(stage2[0]["val_action_rmse_rad"])
    assert float(stage2[-1]["train_loss"]) < float(stage2[1]["train_loss"])


def test_run_folder_holds_config_checkpoint_and_pictures(run: tuple[Path, Path]) -> None:
    recordings, output = run
    config = json.loads((output / "config.json").read_text())
    assert config["recordings"] == str(recordings) and config["stage1_epochs"] == 12
    assert config["augment"] is True
    assert config["conditions"] == {"bowls": ["TG"], "foods": ["granular"], "positions": []}
    checkpoint = output / "checkpoint"
    assert sorted(p.name for p in checkpoint.iterdir()) == [
        "model.json", "model.safetensors", "train_state.json", "train_state.safetensors",
    ]  # fmt: skip
    assert len(list((output / "checkpoints").iterdir())) == 1
    sidecar = json.loads((checkpoint / "model.json").read_text())
    assert sidecar["format_version"] == FORMAT_VERSION and sidecar["progress"]["complete"]
    assert sidecar["resolution"] == {"width_px": 32, "height_px": 24}
    assert len(sidecar["normalization"]["mean_rad"]) == 6
    weights = load_file(checkpoint / "model.safetensors")
    assert "attention.features.0.weight" in weights and "head.control.0.weight" in weights
    for png in ("loss_curves.png", "attention_overlays.png"):
        assert (output / png).read_bytes()[:8] == PNG_SIGNATURE


def test_stage1_augmentation_and_clutter_are_on_unless_turned_off() -> None:
    assert cli.parse_config(["recordings"]).augment
    assert not cli.parse_config(["recordings", "--no-augment"]).augment
    assert cli.parse_config(["recordings"]).clutter
    assert not cli.parse_config(["recordings", "--no-clutter"]).clutter


def test_policy_predicts_the_next_m_joint_vectors(run: tuple[Path, Path]) -> None:
    recordings, output = run
    policy = load_predictor(output / "checkpoint")
    _, sidecar = read_model(output / "checkpoint")
    errors_rad = []
    with open_recording(recordings / sidecar["episodes"]["validation"][0]) as recording:
        for t in range(3, len(recording) - 2):
            history = np.stack([recording.joints(i) for i in range(t - 3, t + 1)])
            predicted = policy.predict(recording.frame_rgb(t), history)
            assert predicted.shape == (2, 6)
            errors_rad.append(
                predicted - np.stack([recording.joints(t + 1), recording.joints(t + 2)])
            )
        first = policy.predict(recording.frame_rgb(0), recording.joints(0)[None])
    assert first.shape == (2, 6) and np.isfinite(first).all()
    assert np.sqrt(np.mean(np.square(errors_rad))) < 0.1
    with pytest.raises(ValueError, match="joint history"):
        policy.predict(np.zeros((48, 64, 3), np.uint8), np.zeros((5, 6)))


def test_stage2_alone_on_the_f1_of_another_run(run: tuple[Path, Path], tmp_path: Path) -> None:
    recordings, output = run
    head_run = tmp_path / "head"
    head_only = ["--stage2-epochs", "3", "--stage1-from", str(output / "checkpoint")]
    code = cli.main([str(recordings), "--output", str(head_run), *head_only, *OPTIONS])
    assert code == 0
    rows = metric_rows(head_run)
    assert [(row["stage"], int(row["epoch"])) for row in rows] == [("2", e) for e in range(4)]
    assert float(rows[-1]["val_loss"]) < float(rows[0]["val_loss"])
    source = load_file(output / "checkpoint" / "model.safetensors")
    taken = load_file(head_run / "checkpoint" / "model.safetensors")
    attention_keys = [key for key in source if key.startswith("attention.")]
    assert attention_keys and all(torch.equal(taken[k], source[k]) for k in attention_keys)
    assert not torch.equal(taken["head.control.0.weight"], source["head.control.0.weight"])
    config = json.loads((head_run / "config.json").read_text())
    assert config["stage1_from"] == str(output / "checkpoint")
    assert json.loads((head_run / "checkpoint" / "model.json").read_text())["progress"]["complete"]
