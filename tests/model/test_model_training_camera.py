"""A checkpoint records the camera rate, control rate and camera intrinsics of its
recordings; recordings that disagree on them are refused before training, and a checkpoint
of the format before these were recorded is refused with a retrain message."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest

from avil_model.checkpoint import FORMAT_VERSION
from avil_model.config import ConditionFilter
from avil_model.data.episodes import labeler_source, load_episodes
from avil_model.data.training_camera import TRAINING_CAMERA_KEY, FieldDifference, TrainingCamera
from avil_model.errors import CheckpointError
from avil_model.evaluation.compatibility import checkpoint_camera
from avil_model.network.predictor import load_predictor
from avil_model.training import cli
from collector.sim.scene_config import SceneConfig
from tests.model_helpers import (
    HEIGHT_PX,
    TINY_NETWORK,
    WIDTH_PX,
    train_at_camera_hz,
    write_labeled_recordings,
)
from tests.recording_helpers import camera

TINY_OPTIONS = ["--resolution", "32x24", "--widths", "8,8,8,8", "--device", "cpu", "--epochs", "1"]


@pytest.fixture(scope="module")
def run_at_15_hz(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The run folder of a finished 1+1-epoch run on recordings made at 15 Hz."""
    return train_at_camera_hz(tmp_path_factory.mktemp("rates"), 15.0).run_dir


def test_the_checkpoint_records_the_rates_and_intrinsics_of_its_recordings(
    run_at_15_hz: Path,
) -> None:
    expected = TrainingCamera(15.0, 60.0, camera(WIDTH_PX, HEIGHT_PX))
    sidecar = json.loads((run_at_15_hz / "checkpoint" / "model.json").read_text())
    assert sidecar["format_version"] == FORMAT_VERSION
    assert sidecar[TRAINING_CAMERA_KEY] == {
        "camera_hz": 15.0,
        "control_hz": 60.0,
        "intrinsics": dataclasses.asdict(camera(WIDTH_PX, HEIGHT_PX)),
    }
    assert checkpoint_camera(run_at_15_hz / "checkpoint") == expected
    assert load_predictor(run_at_15_hz / "checkpoint").training_camera == expected


@pytest.mark.parametrize(
    ("field", "other_hz", "first_hz"), [("camera_hz", 15.0, 30.0), ("control_hz", 120.0, 60.0)]
)
def test_recordings_at_another_rate_are_refused_naming_the_file(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    field: str,
    other_hz: float,
    first_hz: float,
) -> None:
    recordings = tmp_path / "recordings"
    write_labeled_recordings(recordings, episodes=2, frames=4)
    write_labeled_recordings(recordings, episodes=1, frames=4, first_episode=2, **{field: other_hz})
    output = tmp_path / "run"
    assert cli.main([str(recordings), "--output", str(output), *TINY_OPTIONS]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [
        f"avil-train: error: {recordings / 'ep002.mcap'}: {field} is {other_hz:g}, ep000.mcap "
        f"has {first_hz:g}; train on recordings of one camera, camera rate and control rate"
    ]
    assert not output.exists()


def test_recordings_the_condition_filters_leave_out_need_not_agree(tmp_path: Path) -> None:
    recordings = tmp_path / "recordings"
    write_labeled_recordings(recordings, episodes=2, frames=4, label=False)
    other_scene = SceneConfig(bowl="PS", food="liquid", position="P2")
    write_labeled_recordings(
        recordings, episodes=1, frames=4, first_episode=2, scene=other_scene, camera_hz=15.0
    )
    loaded = load_episodes(
        recordings, TINY_NETWORK, ConditionFilter(bowls=("TG",)), labeler_source(False)
    )
    assert [episode.path.name for episode in loaded.episodes] == ["ep000.mcap", "ep001.mcap"]
    assert loaded.camera == TrainingCamera(30.0, 60.0, camera(WIDTH_PX, HEIGHT_PX))


def test_intrinsics_differ_beyond_the_tolerance_only() -> None:
    trained = TrainingCamera(30.0, 60.0, camera(320, 240))
    nudged = dataclasses.replace(trained.intrinsics, fx_px=trained.intrinsics.fx_px + 1e-4)
    assert trained.differences(dataclasses.replace(trained, intrinsics=nudged)) == []
    other = dataclasses.replace(trained.intrinsics, width_px=640, cy_px=200.0)
    assert trained.differences(TrainingCamera(15.0, 60.0, other)) == [
        FieldDifference("camera_hz", 30.0, 15.0),
        FieldDifference("width_px", 320, 640),
        FieldDifference("cy_px", 120.0, 200.0),
    ]


def test_a_checkpoint_of_the_previous_format_is_refused_with_a_retrain_message(
    run_at_15_hz: Path, tmp_path: Path
) -> None:
    previous = tmp_path / "previous"
    shutil.copytree(run_at_15_hz / "checkpoint", previous)
    sidecar = json.loads((previous / "model.json").read_text())
    del sidecar[TRAINING_CAMERA_KEY]
    sidecar["format_version"] = FORMAT_VERSION - 1
    (previous / "model.json").write_text(json.dumps(sidecar))
    for load in (load_predictor, checkpoint_camera):
        with pytest.raises(CheckpointError) as caught:
            load(previous)
        message = str(caught.value)
        assert f"version {FORMAT_VERSION - 1}; this avil reads" in message
        assert "retrain with avil-train" in message and "\n" not in message
