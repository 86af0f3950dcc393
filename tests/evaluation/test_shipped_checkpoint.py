"""A checkpoint shipped as bytes (as a Ray worker gets it) loads the same policy as its
folder, and a bad checkpoint is refused with its own folder's name before any worker."""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

from avil_model.checkpoint import MODEL_SIDECAR
from avil_model.errors import CheckpointError
from avil_model.evaluation.avil_rollout_policy import AvilRolloutPolicy
from avil_model.evaluation.shipped_checkpoint import ShippedCheckpoint
from collector.recording.contract import DEFAULT_CAMERA_HZ
from tests.model_helpers import train_at_camera_hz


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return train_at_camera_hz(tmp_path_factory.mktemp("shipped"), DEFAULT_CAMERA_HZ).checkpoint


def test_the_shipped_bytes_load_the_policy_of_the_folder(checkpoint: Path) -> None:
    shipped = pickle.loads(pickle.dumps(ShippedCheckpoint.read(checkpoint)))
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    history_rad = rng.normal(0.0, 0.3, (4, 6))

    from_bytes = shipped.load_policy().policy.predict(rgb, history_rad)
    from_folder = AvilRolloutPolicy.from_checkpoint(checkpoint).policy.predict(rgb, history_rad)

    np.testing.assert_array_equal(from_bytes, from_folder)


def test_an_unfinished_checkpoint_is_refused_by_its_folder_name(
    checkpoint: Path, tmp_path: Path
) -> None:
    unfinished = tmp_path / "unfinished"
    shutil.copytree(checkpoint, unfinished)
    sidecar = json.loads((unfinished / MODEL_SIDECAR).read_text())
    sidecar["progress"]["complete"] = False
    (unfinished / MODEL_SIDECAR).write_text(json.dumps(sidecar))

    with pytest.raises(CheckpointError, match=f"^{unfinished}: training stopped"):
        ShippedCheckpoint.read(unfinished)
