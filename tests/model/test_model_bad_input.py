"""Bad input to `avil-train` and `load_predictor`: a one-line message that says what to do,
exit code 2, no traceback; pickle checkpoints are refused without being unpickled."""

from __future__ import annotations

import dataclasses
import json
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from foxglove_schemas_protobuf.JointState_pb2 import JointState
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates

from avil_model.errors import CheckpointError, TrainingInputError
from avil_model.network.predictor import load_predictor
from avil_model.training import cli
from avil_model.training.run_dir import CONFIG_JSON, prepare_run_dir
from avil_model.training.train import train
from collector.recording import codecs
from tests.model_helpers import TINY_NETWORK, tiny_config, write_labeled_recordings

TINY_OPTIONS = ["--resolution", "32x24", "--widths", "8,8,8,8", "--device", "cpu", "--epochs", "1"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A finished 1+1-epoch run: (recordings, run folder)."""
    root = tmp_path_factory.mktemp("bad_input")
    recordings = root / "recordings"
    write_labeled_recordings(recordings, episodes=3, frames=12)
    config = tiny_config(recordings, root / "run", stage1_epochs=1, stage2_epochs=1)
    train(config)
    return recordings, config.output


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    """The one line `avil-train` printed on stderr; asserts exit code 2."""
    assert cli.main([*args, *TINY_OPTIONS]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("avil-train: error: ")
    return lines[0]


def test_missing_and_empty_folders(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nowhere"
    output = tmp_path / "run"
    assert f"{missing}: no such folder" in run_cli(capsys, str(missing), "--output", str(output))
    empty = tmp_path / "empty"
    empty.mkdir()
    assert "no recordings (*.mcap)" in run_cli(capsys, str(empty), "--output", str(output))
    assert not output.exists()


def test_unlabeled_recordings_say_how_many_frames_are_labeled_and_how_to_label(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    recordings = tmp_path / "recordings"
    write_labeled_recordings(recordings, episodes=2, frames=6, label=False)
    line = run_cli(capsys, str(recordings), "--output", str(tmp_path / "run"))
    assert "0 of 12 frames in 2 recordings have bowl labels" in line
    assert f"avil-label {recordings}" in line


def test_filters_that_match_nothing_and_a_single_episode(
    trained: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    recordings, _ = trained
    line = run_cli(capsys, str(recordings), "--output", str(tmp_path / "r"), "--bowl", "PL")
    assert "no recordings match the condition filters" in line and "TG/granular/P1 x3" in line
    single = tmp_path / "single"
    single.mkdir()
    shutil.copy(recordings / "ep000.mcap", single)
    line = run_cli(capsys, str(single), "--output", str(tmp_path / "r2"))
    assert "needs at least 2 recordings" in line


def test_recordings_of_another_robot_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def other_robot(positions_rad: np.ndarray, log_time_ns: int) -> JointStates:
        joints = [
            JointState(name=f"joint_{i}", position=float(p)) for i, p in enumerate(positions_rad)
        ]
        return JointStates(joints=joints)

    joints = dataclasses.replace(codecs.JOINT_STATES, encode=other_robot)
    table = tuple(joints if c is codecs.JOINT_STATES else c for c in codecs.FRAME_CODECS)
    monkeypatch.setattr(codecs, "FRAME_CODECS", table)
    recordings = tmp_path / "recordings"
    write_labeled_recordings(recordings, episodes=2, frames=4, label=False)
    monkeypatch.undo()
    line = run_cli(capsys, str(recordings), "--output", str(tmp_path / "run"))
    assert "ep000.mcap" in line and "are not the UR5e's" in line


def test_an_existing_run_needs_resume_with_the_same_options(
    trained: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    recordings, run = trained
    line = run_cli(capsys, str(recordings), "--output", str(run))
    assert "already holds a run; pass --resume" in line
    line = run_cli(capsys, str(recordings), "--output", str(run), "--resume", "--seed", "5")
    assert "--resume with different" in line and "seed" in line


def test_a_run_started_before_an_option_existed_resumes_as_if_it_had_its_default(
    tmp_path: Path,
) -> None:
    config = tiny_config(tmp_path / "recordings", tmp_path / "run", resume=True)
    older = config.to_dict()
    del older["stage2_retargets"]
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / CONFIG_JSON).write_text(json.dumps(older))

    assert prepare_run_dir(config, write=False) is None
    with pytest.raises(TrainingInputError, match="--resume with different stage2_retargets"):
        prepare_run_dir(dataclasses.replace(config, stage2_retargets=2), write=False)


def test_stage1_from_a_checkpoint_of_another_shape_or_other_episodes(
    trained: tuple[Path, Path], tmp_path: Path
) -> None:
    recordings, run = trained
    wider = dataclasses.replace(TINY_NETWORK, conv_widths=(8, 8, 8, 16))
    with pytest.raises(TrainingInputError, match="its f1 has another conv_widths than this run"):
        train(
            tiny_config(recordings, tmp_path / "a", network=wider, stage1_from=run / "checkpoint")
        )
    with pytest.raises(TrainingInputError, match="trained and validated on other episodes"):
        train(tiny_config(recordings, tmp_path / "b", seed=1, stage1_from=run / "checkpoint"))
    with pytest.raises(TrainingInputError, match="no such checkpoint folder"):
        train(tiny_config(recordings, tmp_path / "c", stage1_from=tmp_path / "nowhere"))
    unfinished = copy_checkpoint(run, tmp_path / "unfinished")
    progress = json.loads((unfinished / "model.json").read_text())["progress"]
    edit_sidecar(unfinished, "progress", {**progress, "stage": 1, "epoch": 0})
    with pytest.raises(TrainingInputError, match="stage 1 stopped at epoch 0 of 1; finish"):
        train(tiny_config(recordings, tmp_path / "d", stage1_from=unfinished))


def copy_checkpoint(run: Path, destination: Path) -> Path:
    shutil.copytree(run / "checkpoint", destination)
    return destination


def edit_sidecar(checkpoint: Path, key: str, value: object) -> None:
    sidecar_path = checkpoint / "model.json"
    sidecar = json.loads(sidecar_path.read_text())
    sidecar[key] = value
    sidecar_path.write_text(json.dumps(sidecar))


def test_checkpoints_of_another_version_or_joint_order_are_refused(
    trained: tuple[Path, Path], tmp_path: Path
) -> None:
    _, run = trained
    assert load_predictor(run / "checkpoint").predict(
        np.zeros((48, 64, 3), np.uint8), np.zeros((4, 6))
    ).shape == (2, 6)
    future = copy_checkpoint(run, tmp_path / "future")
    edit_sidecar(future, "format_version", 99)
    with pytest.raises(
        CheckpointError, match="version 99; this avil reads avil-checkpoint versions"
    ):
        load_predictor(future)
    reordered = copy_checkpoint(run, tmp_path / "reordered")
    names = json.loads((reordered / "model.json").read_text())["joint_names"]
    edit_sidecar(reordered, "joint_names", names[::-1])
    with pytest.raises(CheckpointError, match=r"joint names .* differ from this robot's"):
        load_predictor(reordered)
    mismatched = copy_checkpoint(run, tmp_path / "mismatched")
    network = json.loads((mismatched / "model.json").read_text())["network"]
    edit_sidecar(mismatched, "network", {**network, "conv_widths": [16, 16, 16, 16]})
    with pytest.raises(CheckpointError, match="do not describe one AVIL network") as caught:
        load_predictor(mismatched)
    assert "\n" not in str(caught.value)


class _Payload:
    """Unpickling this would create the marker file."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (Path.touch, (str(self.marker),))  # type: ignore[return-value]


def test_pickle_checkpoints_are_refused_without_unpickling(tmp_path: Path) -> None:
    marker = tmp_path / "code_ran"
    folder = tmp_path / "pickled"
    folder.mkdir()
    torch.save({"weights": _Payload(marker)}, folder / "model.pt")
    (folder / "raw.pkl").write_bytes(pickle.dumps(_Payload(marker)))
    for path in (folder, folder / "model.pt", folder / "raw.pkl"):
        with pytest.raises(CheckpointError, match="a pickle checkpoint"):
            load_predictor(path)
    assert not marker.exists()


def test_bad_options_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for options in (["--resolution", "abc"], ["--widths", "16,16"], ["--epochs", "0"]):
        with pytest.raises(SystemExit) as caught:
            cli.main([str(tmp_path), "--output", str(tmp_path / "run"), *options])
        assert caught.value.code == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("avil-train: error: "), lines
    assert not (tmp_path / "run").exists()
