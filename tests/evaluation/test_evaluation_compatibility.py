"""`avil-eval` refuses a checkpoint trained at another camera rate, control rate or camera
than the evaluation runs at, before any trial, with one line naming the field and both
values; a checkpoint trained at the evaluation's own runs."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from avil_model.data.training_camera import TrainingCamera
from avil_model.errors import CheckpointError
from avil_model.evaluation.cli import main
from avil_model.evaluation.compatibility import require_matching_camera
from avil_model.evaluation.rollout import RolloutConfig
from avil_model.evaluation.runner import RESULTS_FILE
from collector.sim.scene_config import SceneConfig
from tests.evaluation_helpers import SCENE_CAMERA, trained_on
from tests.model_helpers import train_at_camera_hz

ONE_TRIAL = [
    "--trials", "1", "--workers", "1", "--method", "avil", "--no-distractor-test",
    "--bowl", "TG", "--food", "granular", "--position", "P1",
]  # fmt: skip


@pytest.fixture(scope="module")
def checkpoint_at_15_hz(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The checkpoint of a finished 1+1-epoch run on recordings made at 15 Hz."""
    return train_at_camera_hz(tmp_path_factory.mktemp("compatibility"), 15.0).checkpoint


def with_fx_px(fx_px: float) -> TrainingCamera:
    """The scene camera with another focal length."""
    intrinsics = dataclasses.replace(SCENE_CAMERA.intrinsics, fx_px=fx_px)
    return dataclasses.replace(SCENE_CAMERA, intrinsics=intrinsics)


def test_avil_eval_refuses_a_15_hz_checkpoint_at_30_hz_before_any_trial(
    checkpoint_at_15_hz: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    checkpoint = trained_on(
        checkpoint_at_15_hz, tmp_path / "ckpt", dataclasses.replace(SCENE_CAMERA, camera_hz=15.0)
    )
    output = tmp_path / "eval"
    assert main([str(checkpoint), "--output", str(output), *ONE_TRIAL]) == 2
    assert capsys.readouterr().err.splitlines() == [
        f"avil-eval: {checkpoint}: the checkpoint was trained on 15 Hz camera frames but this "
        "evaluation runs the camera at 30 Hz; retrain on recordings made at this evaluation's "
        "rates and camera"
    ]
    assert not (output / RESULTS_FILE).exists()


def test_the_recorded_camera_is_compared_too(
    checkpoint_at_15_hz: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    output = tmp_path / "eval"
    assert main([str(checkpoint_at_15_hz), "--output", str(output), *ONE_TRIAL]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1
    assert "trained on 15 Hz camera frames but this evaluation runs the camera at 30 Hz" in error
    assert "trained on camera intrinsics width_px 64, height_px 48, fx_px 300.5" in error
    assert "scene camera has width_px 320, height_px 240" in error
    assert not (output / RESULTS_FILE).exists()


def test_another_control_rate_or_intrinsics_name_the_field_and_both_values(
    checkpoint_at_15_hz: Path, tmp_path: Path
) -> None:
    checkpoint = trained_on(checkpoint_at_15_hz, tmp_path / "ckpt", SCENE_CAMERA)
    require_matching_camera(checkpoint, RolloutConfig())
    with pytest.raises(
        CheckpointError,
        match="trained at a 60 Hz control rate but this evaluation's scene controls at 120 Hz",
    ):
        require_matching_camera(checkpoint, RolloutConfig(), SceneConfig(control_rate_hz=120.0))
    fx_px = SCENE_CAMERA.intrinsics.fx_px
    nudged = trained_on(checkpoint_at_15_hz, tmp_path / "nudged", with_fx_px(fx_px + 1e-4))
    require_matching_camera(nudged, RolloutConfig())
    wider = trained_on(checkpoint_at_15_hz, tmp_path / "wider", with_fx_px(fx_px + 1))
    with pytest.raises(CheckpointError) as caught:
        require_matching_camera(wider, RolloutConfig())
    assert (
        f"trained on camera intrinsics fx_px {fx_px + 1:g} but this evaluation's scene camera "
        f"has fx_px {fx_px:g}"
    ) in str(caught.value)


def test_a_checkpoint_trained_at_the_evaluations_rates_and_camera_runs(
    checkpoint_at_15_hz: Path, tmp_path: Path
) -> None:
    checkpoint = trained_on(checkpoint_at_15_hz, tmp_path / "ckpt", SCENE_CAMERA)
    output = tmp_path / "eval"
    argv = [str(checkpoint), "--output", str(output), *ONE_TRIAL, "--timeout-s", "0.5"]
    assert main(argv) == 0
    rows = [json.loads(line) for line in (output / RESULTS_FILE).read_text().splitlines()]
    assert [(row["method"], row["bowl"]) for row in rows] == [("avil", "TG")]
