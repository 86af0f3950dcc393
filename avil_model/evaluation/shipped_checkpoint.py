"""A checkpoint's model files as bytes, so a worker on another machine loads the same policy.

On a cluster the driver's checkpoint folder need not exist on the workers; the two files a
policy needs (safetensors weights and their JSON sidecar) travel as plain bytes instead, and
the worker writes them into a scratch folder and loads that like any checkpoint: no pickle
of model code is involved anywhere.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from avil_model.checkpoint import MODEL_SIDECAR, MODEL_WEIGHTS
from avil_model.evaluation.avil_rollout_policy import AvilRolloutPolicy
from avil_model.network.predictor import load_predictor


@dataclass(frozen=True)
class ShippedCheckpoint:
    """The model files of one checkpoint folder, by file name."""

    files: dict[str, bytes]

    @classmethod
    def read(cls, folder: Path) -> ShippedCheckpoint:
        """Check the folder holds a finished AVIL policy (a bad one is a `CheckpointError`
        naming it, here, before any worker starts), then read its model files."""
        load_predictor(folder)
        return cls({name: (folder / name).read_bytes() for name in (MODEL_WEIGHTS, MODEL_SIDECAR)})

    def load_policy(self) -> AvilRolloutPolicy:
        """The rollout policy of these files, loaded from a scratch copy of them."""
        with tempfile.TemporaryDirectory(prefix="avil-checkpoint-") as scratch:
            for name, data in self.files.items():
                (Path(scratch) / name).write_bytes(data)
            return AvilRolloutPolicy.from_checkpoint(Path(scratch))
