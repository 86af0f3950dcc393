"""Which conditions a checkpoint was trained on, so evaluation can mark the rest zero-shot."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from avil_model.checkpoint import read_model
from avil_model.errors import CheckpointError
from collector.recording import contract

TRAINED_CONDITIONS_KEY = "training_conditions"
"""Sidecar key: {"bowl": [...], "food": [...], "position": [...]} of the training episodes."""


def conditions_of(scene_configs: list[dict[str, Any]]) -> dict[str, list[str]]:
    """The sorted distinct bowls, foods and positions of some episodes' scene configs."""
    return {
        key: sorted({str(config[key]) for config in scene_configs if key in config})
        for key in contract.CONDITION_KEYS
    }


def trained_conditions(checkpoint_dir: Path) -> dict[str, list[str]]:
    """Bowls, foods and positions present in the checkpoint's training episodes."""
    _weights, sidecar = read_model(Path(checkpoint_dir))
    conditions = sidecar.get(TRAINED_CONDITIONS_KEY)
    if not isinstance(conditions, dict):
        raise CheckpointError(
            f"{checkpoint_dir}: the checkpoint does not say what it was trained on; "
            "retrain it with this avil-train"
        )
    return {key: list(conditions.get(key, [])) for key in contract.CONDITION_KEYS}
