"""A run killed with SIGKILL mid-epoch and resumed reproduces the uninterrupted run's
losses; a non-finite loss stops training and keeps the last good checkpoint."""

from __future__ import annotations

import csv
import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from avil_model.checkpoint import latest_checkpoint, read_model
from avil_model.errors import CheckpointError, TrainingDiverged
from avil_model.network.predictor import load_predictor
from avil_model.training.train import train
from tests.model_helpers import tiny_config, write_labeled_recordings

REPO = Path(__file__).resolve().parents[2]
KILL_AT = "s1-e0001-b000006"  # stage 1, second epoch, after 6 of its 12 batches
MID_EPOCH = "-b000006"  # or the next mid-epoch checkpoint, should the poll miss that one
LOSS_COLUMNS = ("stage", "epoch", "train_loss", "val_loss", "val_centroid_in_box", "val_mask_iou")


@pytest.fixture(scope="module")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("resume") / "recordings"
    write_labeled_recordings(folder, episodes=6, frames=24)
    return folder


OPTIONS = {"stage1_epochs": 3, "stage2_epochs": 2, "checkpoint_every_steps": 6}


def command(recordings: Path, output: Path) -> list[str]:
    """The CLI form of `tiny_config(recordings, output, **OPTIONS)`."""
    return [
        sys.executable, "-m", "avil_model.training.cli", str(recordings), "--output", str(output),
        "--stage1-epochs", "3", "--stage2-epochs", "2", "--checkpoint-every-steps", "6",
        "--resolution", "32x24", "--widths", "8,8,8,8", "--stage1-lr", "3e-3",
        "--stage2-lr", "1e-3", "--validation-fraction", "0.25", "--device", "cpu",
        "--threads", "1",
    ]  # fmt: skip


def losses(output: Path) -> list[tuple[str, ...]]:
    with open(output / "metrics.csv") as stream:
        return [tuple(row[key] for key in LOSS_COLUMNS) for row in csv.DictReader(stream)]


def test_resume_after_sigkill_reproduces_the_uninterrupted_losses(
    recordings: Path, tmp_path: Path
) -> None:
    whole = tiny_config(recordings, tmp_path / "whole", **OPTIONS)
    train(whole)

    killed = tiny_config(recordings, tmp_path / "killed", **OPTIONS)
    environment = {**os.environ, "PYTHONPATH": str(REPO)}
    process = subprocess.Popen(
        command(recordings, killed.output), env=environment, stderr=subprocess.DEVNULL
    )
    link = killed.output / "checkpoint"

    def mid_epoch_from_kill_at() -> bool:
        name = Path(os.readlink(link)).name if link.is_symlink() else ""
        return name >= KILL_AT and name.endswith(MID_EPOCH)

    while process.poll() is None and not mid_epoch_from_kill_at():
        time.sleep(0.005)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert process.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    checkpoint = latest_checkpoint(killed.output)
    assert checkpoint is not None
    progress = read_model(checkpoint)[1]["progress"]
    assert progress["step"] == 6 and not progress["complete"]
    with pytest.raises(CheckpointError, match="finish it with"):
        load_predictor(link)

    train(dataclasses.replace(killed, resume=True))
    assert losses(killed.output) == losses(whole.output)
    assert len(losses(whole.output)) == (3 + 1) + (2 + 1)
    assert [p.name for p in (killed.output / "checkpoints").iterdir()] == ["s2-e0002-b000000"]


def test_non_finite_loss_stops_and_keeps_the_last_good_checkpoint(
    recordings: Path, tmp_path: Path
) -> None:
    config = tiny_config(recordings, tmp_path / "run", stage1_epochs=2, stage2_lr=1e30)
    with pytest.raises(TrainingDiverged) as caught:
        train(config)
    message = str(caught.value)
    assert "stage 2 epoch 1" in message and "loss is" in message
    kept = latest_checkpoint(config.output)
    assert kept is not None and str(kept) in message
    _, sidecar = read_model(kept)
    assert "--resume" in message
    assert sidecar["progress"] == {
        "stage": 1, "epoch": 2, "step": 0, "stage1_epochs": 2, "stage2_epochs": 3,
        "complete": False,
    }  # fmt: skip
    result = train(dataclasses.replace(config, stage2_lr=1e-3, resume=True))
    assert [(row["stage"], row["epoch"]) for row in result.rows][-4:] == [
        (2, 0),
        (2, 1),
        (2, 2),
        (2, 3),
    ]
    assert load_predictor(config.output / "checkpoint").predict(
        np.zeros((48, 64, 3), np.uint8), np.zeros((4, 6))
    ).shape == (2, 6)
