"""Which conditions a checkpoint was trained on, so evaluation can mark the rest zero-shot."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from avil_model.checkpoint import read_model
from avil_model.errors import CheckpointError
from collector.recording import contract

TRAINED_CONDITIONS_KEY = "training_conditions"
"""Sidecar key: {"bowl": [...], "food": [...], "position": [...], "placed_bowl_xy_m":
[[x, y], ...]} of the training episodes."""


def conditions_of(scene_configs: list[dict[str, Any]]) -> dict[str, list[Any]]:
    """The sorted distinct bowls, foods and positions of some episodes' scene configs, and
    where each episode's bowl stood (for episodes whose station recorded it)."""
    conditions: dict[str, list[Any]] = {
        key: sorted({str(config[key]) for config in scene_configs if key in config})
        for key in contract.CONDITION_KEYS
    }
    conditions[contract.SCENE_KEY_PLACED_BOWL_XY] = [
        [float(value) for value in config[contract.SCENE_KEY_PLACED_BOWL_XY]]
        for config in scene_configs
        if contract.SCENE_KEY_PLACED_BOWL_XY in config
    ]
    return conditions


def trained_conditions(checkpoint_dir: Path) -> dict[str, list[Any]]:
    """Bowls, foods and positions present in the checkpoint's training episodes, and where
    their bowls stood (`contract.SCENE_KEY_PLACED_BOWL_XY`; empty for older checkpoints)."""
    _weights, sidecar = read_model(Path(checkpoint_dir))
    conditions = sidecar.get(TRAINED_CONDITIONS_KEY)
    if not isinstance(conditions, dict):
        raise CheckpointError(
            f"{checkpoint_dir}: the checkpoint does not say what it was trained on; "
            "retrain it with this avil-train"
        )
    keys = (*contract.CONDITION_KEYS, contract.SCENE_KEY_PLACED_BOWL_XY)
    return {key: list(conditions.get(key, [])) for key in keys}


NEAR_TRAINING_M = 0.05
"""A named position counts as trained when a training bowl stood this close to its point."""


def positions_near_training(
    placed_bowl_xy_m: list[list[float]], positions_m: Mapping[str, tuple[float, float]]
) -> list[str]:
    """The names of `positions_m` within `NEAR_TRAINING_M` of a training bowl's placement."""
    if not placed_bowl_xy_m:
        return []
    placed = np.asarray(placed_bowl_xy_m, dtype=float)
    return [
        name
        for name, xy in positions_m.items()
        if np.min(np.linalg.norm(placed - np.asarray(xy), axis=1)) <= NEAR_TRAINING_M
    ]
