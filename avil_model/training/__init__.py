"""Two-stage training: the stages, the loop, resumable state, checkpoints and the run folder."""

from avil_model.checkpoint import latest_checkpoint, read_model
from avil_model.training.train import RunResult, train
from avil_model.training.trained_conditions import trained_conditions

__all__ = ["RunResult", "latest_checkpoint", "read_model", "train", "trained_conditions"]
