"""Checkpoints on disk: safetensors weights with JSON beside them, written atomically.

    <run>/checkpoint -> checkpoints/s1-e0003-b000000   (a symlink, swapped atomically)
    <run>/checkpoints/s1-e0003-b000000/
        model.safetensors     f1-f4 weights
        model.json            format version, network config, joint names, resolution,
                              joint normalization, training progress, the training data's
                              conditions, episodes, camera and control rates and camera
                              intrinsics
        train_state.safetensors / train_state.json   optimizer, RNG and sampler position

A checkpoint folder is complete before the symlink points at it, so a kill at any moment
leaves the previous checkpoint or the new one. Nothing here unpickles: a torch.save file
is refused, since loading a pickle can run any code it carries.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from avil_model.errors import CheckpointError
from collector.recording import contract
from collector.recording.durable_files import fsync_path

FORMAT_NAME = "avil-checkpoint"
# 2: the head works in displacements; 3: it standardizes the centroid; 4: the sidecar records
# the training data's camera rate, control rate and camera intrinsics (training_camera)
FORMAT_VERSION = 4
READABLE_FORMAT_VERSIONS = frozenset({4})
MODEL_WEIGHTS = "model.safetensors"
MODEL_SIDECAR = "model.json"
STATE_TENSORS = "train_state.safetensors"
STATE_SIDECAR = "train_state.json"
LATEST_LINK = "checkpoint"
CHECKPOINTS_DIR = "checkpoints"
PICKLE_SUFFIXES = (".pt", ".pth", ".pkl", ".pickle", ".ckpt", ".bin")


def write_checkpoint(
    run_dir: Path,
    name: str,
    model: dict[str, torch.Tensor],
    sidecar: dict[str, Any],
    state_tensors: dict[str, torch.Tensor],
    state: dict[str, Any],
) -> Path:
    """Write checkpoint `name` and point `<run>/checkpoint` at it; older ones are removed."""
    folder = run_dir / CHECKPOINTS_DIR
    temp = folder / f".{name}.tmp"
    shutil.rmtree(temp, ignore_errors=True)
    temp.mkdir(parents=True)
    save_file({key: value.contiguous() for key, value in model.items()}, temp / MODEL_WEIGHTS)
    save_file(
        {key: value.contiguous() for key, value in state_tensors.items()}, temp / STATE_TENSORS
    )
    full_sidecar = {"format": FORMAT_NAME, "format_version": FORMAT_VERSION, **sidecar}
    (temp / MODEL_SIDECAR).write_text(json.dumps(full_sidecar, indent=2))
    (temp / STATE_SIDECAR).write_text(json.dumps(state))
    for path in temp.iterdir():
        fsync_path(path)
    final = folder / name
    shutil.rmtree(final, ignore_errors=True)
    os.rename(temp, final)
    fsync_path(folder)
    link_temp = run_dir / f".{LATEST_LINK}.tmp"
    link_temp.unlink(missing_ok=True)
    link_temp.symlink_to(Path(CHECKPOINTS_DIR) / name)
    os.replace(link_temp, run_dir / LATEST_LINK)
    fsync_path(run_dir)
    for old in folder.iterdir():
        if old.name != name:
            shutil.rmtree(old, ignore_errors=True)
    return final


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The checkpoint `<run>/checkpoint` points at, or None when there is none yet."""
    link = run_dir / LATEST_LINK
    return link.resolve() if link.is_dir() else None


def read_model(checkpoint_dir: Path) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Weights and sidecar of a checkpoint folder, checked against this avil."""
    checkpoint_dir = Path(checkpoint_dir)
    _refuse_pickle(checkpoint_dir)
    weights_path, sidecar_path = checkpoint_dir / MODEL_WEIGHTS, checkpoint_dir / MODEL_SIDECAR
    if not weights_path.is_file() or not sidecar_path.is_file():
        raise CheckpointError(
            f"{checkpoint_dir}: not an avil checkpoint (needs {MODEL_WEIGHTS} and {MODEL_SIDECAR})"
        )
    sidecar = _read_json(sidecar_path)
    version = sidecar.get("format_version")
    if sidecar.get("format") != FORMAT_NAME or version not in READABLE_FORMAT_VERSIONS:
        raise CheckpointError(
            f"{sidecar_path}: checkpoint format {sidecar.get('format')!r} version {version!r}; "
            f"this avil reads {FORMAT_NAME} versions {sorted(READABLE_FORMAT_VERSIONS)}: "
            "retrain with avil-train or use the avil version that wrote it"
        )
    if tuple(sidecar.get("joint_names", ())) != contract.JOINT_NAMES:
        raise CheckpointError(
            f"{sidecar_path}: joint names {sidecar.get('joint_names')} differ from this robot's "
            f"{list(contract.JOINT_NAMES)}; retrain on recordings of this robot"
        )
    return _load_tensors(weights_path), sidecar


def read_train_state(checkpoint_dir: Path) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Optimizer, RNG and sampler state of a checkpoint folder."""
    return (
        _load_tensors(checkpoint_dir / STATE_TENSORS),
        _read_json(checkpoint_dir / STATE_SIDECAR),
    )


def _refuse_pickle(path: Path) -> None:
    candidates = [path] if path.is_file() else list(path.glob("*")) if path.is_dir() else []
    pickles = [p for p in candidates if p.suffix in PICKLE_SUFFIXES]
    if pickles and not (path / MODEL_WEIGHTS).is_file():
        raise CheckpointError(
            f"{pickles[0]}: a pickle checkpoint (torch.save); avil loads only safetensors with a "
            "JSON sidecar, because unpickling can run any code the file carries"
        )
    if not path.exists():
        raise CheckpointError(f"{path}: no such checkpoint folder")
    if path.is_file():
        raise CheckpointError(f"{path}: give the checkpoint folder (e.g. runs/avil/checkpoint)")


def _load_tensors(path: Path) -> dict[str, torch.Tensor]:
    try:
        return load_file(path)
    except (SafetensorError, OSError) as error:
        raise CheckpointError(f"{path}: unreadable safetensors file: {error}") from error


def _read_json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise CheckpointError(f"{path}: unreadable JSON: {error}") from error
