"""What the evaluation tests share: the smallest grid (the baseline, TG granular at P1), and
checkpoints that say they were trained through the evaluation's own camera."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from avil_model.data.training_camera import TRAINING_CAMERA_KEY, TrainingCamera
from avil_model.evaluation.compatibility import evaluated_camera
from avil_model.evaluation.grid import GridSpec
from avil_model.evaluation.rollout import RolloutConfig
from collector.sim.scene_config import SceneConfig

TINY_BASELINE_GRID = GridSpec(
    methods=("baseline",),
    bowls=("TG",),
    foods=("granular",),
    positions=("P1",),
    trials=2,
    distractor_test=False,
)
"""Two baseline trials of one scene, a few seconds each."""

SCENE_CAMERA = evaluated_camera(RolloutConfig(), SceneConfig())
"""The camera and rates an evaluation runs at by default."""


def trained_on(checkpoint: Path, destination: Path, camera: TrainingCamera) -> Path:
    """A copy of `checkpoint` whose sidecar says it was trained with `camera`."""
    shutil.copytree(checkpoint, destination)
    sidecar = json.loads((destination / "model.json").read_text())
    sidecar[TRAINING_CAMERA_KEY] = camera.to_dict()
    (destination / "model.json").write_text(json.dumps(sidecar))
    return destination
