"""The smallest evaluation grid the runner tests share: the baseline, TG granular at P1."""

from __future__ import annotations

from avil_model.evaluation.grid import GridSpec

TINY_BASELINE_GRID = GridSpec(
    methods=("baseline",),
    bowls=("TG",),
    foods=("granular",),
    positions=("P1",),
    trials=2,
    distractor_test=False,
)
"""Two baseline trials of one scene, a few seconds each."""
