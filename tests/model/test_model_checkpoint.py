"""Checkpoint writes are atomic: a write that dies at any step leaves the previous
checkpoint in place and loadable, and the next write cleans up after it."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch

from avil_model import checkpoint
from avil_model.checkpoint import (
    latest_checkpoint,
    read_model,
    read_train_state,
    write_checkpoint,
)
from collector.recording import contract


def write(run_dir: Path, name: str, value: float) -> Path:
    return write_checkpoint(
        run_dir,
        name,
        {"weight": torch.full((3,), value)},
        {"joint_names": list(contract.JOINT_NAMES), "value": value},
        {"optimizer.0.step": torch.tensor(value)},
        {"position": name},
    )


@pytest.mark.parametrize("dies_in", ["save_file", "rename", "replace"])
def test_a_write_that_dies_leaves_the_previous_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, dies_in: str
) -> None:
    first = write(tmp_path, "first", 1.0)

    def die(*args: object, **kwargs: object) -> None:
        raise OSError("killed")

    target = {"save_file": checkpoint, "rename": checkpoint.os, "replace": checkpoint.os}[dies_in]
    with monkeypatch.context() as patch:
        patch.setattr(target, dies_in, die)
        with pytest.raises(OSError, match="killed"):
            write(tmp_path, "second", 2.0)
    assert latest_checkpoint(tmp_path) == first.resolve()
    weights, sidecar = read_model(tmp_path / "checkpoint")
    assert weights["weight"].tolist() == [1.0] * 3 and sidecar["value"] == 1.0
    assert read_train_state(tmp_path / "checkpoint")[1] == {"position": "first"}

    third = write(tmp_path, "third", 3.0)
    assert latest_checkpoint(tmp_path) == third.resolve()
    assert sorted(os.listdir(tmp_path / "checkpoints")) == ["third"]
    assert read_model(tmp_path / "checkpoint")[1]["value"] == 3.0
