"""Two CPU processes under torchrun (DDP, gloo) train one run and write one checkpoint."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from avil_model.network.predictor import load_predictor
from avil_model.training.distributed import default_threads
from tests.model_helpers import write_labeled_recordings

REPO = Path(__file__).resolve().parents[2]


def test_two_processes_share_each_epoch_and_write_one_checkpoint(tmp_path: Path) -> None:
    recordings = tmp_path / "recordings"
    write_labeled_recordings(recordings, episodes=5, frames=24)  # 4 train episodes, 1 held out
    output = tmp_path / "run"
    result = subprocess.run(
        [
            sys.executable, "-m", "torch.distributed.run", "--standalone",
            "--nproc_per_node", "2", "-m", "avil_model.training.cli", str(recordings),
            "--output", str(output), "--stage1-epochs", "2", "--stage2-epochs", "2",
            "--resolution", "32x24", "--widths", "8,8,8,8", "--device", "cpu",
        ],
        env={**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1"},
        capture_output=True,
        text=True,
        timeout=240,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.count("avil-train: ") == 1, result.stdout
    # 96 labeled frames (88 stage-2 samples) split over 2 processes: 6 batches of 8 each
    # per epoch, where one process would take 12 (11).
    assert "stage 1: attention: 100%|██████████| 12/12" in result.stderr
    assert "stage 2: action: 100%|██████████| 12/12" in result.stderr
    assert [p.name for p in (output / "checkpoints").iterdir()] == ["s2-e0002-b000000"]
    state = json.loads((output / "checkpoint" / "train_state.json").read_text())
    assert state["world_size"] == 2
    rows = state["rows"]
    assert [(row["stage"], row["epoch"]) for row in rows] == [
        (1, 0), (1, 1), (1, 2), (2, 0), (2, 1), (2, 2),
    ]  # fmt: skip
    assert rows[2]["val_loss"] < rows[0]["val_loss"]
    assert rows[5]["val_loss"] < rows[3]["val_loss"]
    policy = load_predictor(output / "checkpoint")
    assert policy.predict(np.zeros((48, 64, 3), np.uint8), np.zeros((4, 6))).shape == (2, 6)


def test_default_threads_share_the_cores_and_drop_to_one_on_a_busy_machine(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(os, "cpu_count", lambda: 8)
    monkeypatch.setattr(os, "getloadavg", lambda: (0.5, 0.5, 0.5))
    assert default_threads(1) == 8 and default_threads(2) == 4 and default_threads(16) == 1
    monkeypatch.setattr(os, "getloadavg", lambda: (4.0, 1.0, 1.0))
    assert default_threads(1) == 1
