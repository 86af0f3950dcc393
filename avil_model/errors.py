"""Errors of avil_model that a person fixes: one line naming the file or field and what to do."""

from __future__ import annotations


class TrainingInputError(ValueError):
    """Bad recordings, labels, options or checkpoints; the CLI prints it and exits 2."""


class CheckpointError(TrainingInputError):
    """A checkpoint this avil cannot load: missing, pickle, another version or robot."""


class TrainingDiverged(RuntimeError):
    """A non-finite loss; the message names the last good checkpoint."""
