"""Bootstrap intervals over trainings and trials, and the spread between trainings.

A result of the evaluation depends on two draws: the training (a run: its demos, its
initial weights, its batches) and the trial scenes it is scored on. `hierarchical_interval`
takes one group's scores as one array per run and resamples both levels, `resamples` times:

1. draw as many runs as there are, uniformly with replacement;
2. within each drawn run, draw as many of its trials as it has, uniformly with replacement;
3. the statistic is the mean over the drawn runs of each drawn run's trial mean, so every
   training weighs the same whatever its number of trials.

The interval is the percentile interval of those statistics: the (1 − confidence) / 2 and
(1 + confidence) / 2 quantiles, 95 % by default. The point estimate is the same statistic on
the data as it is: the mean of the per-run means. With a single run step 1 always draws that
run, so the interval is over its trials only.

A paired difference (AVIL − baseline on the same scene, or with − without distractors)
is resampled the same two-level way: pass the per-scene differences as the samples.

Each call seeds its own generator with `BootstrapConfig.seed`, so an interval depends only
on its samples and the config, not on what was computed before it: reports are
reproducible.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BootstrapConfig:
    """How the intervals are resampled."""

    resamples: int = 2000
    confidence: float = 0.95
    seed: int = 0  # seeds a fresh generator per interval

    def __post_init__(self) -> None:
        if self.resamples < 1:
            raise ValueError(f"resamples must be at least 1, got {self.resamples}")
        if not 0 < self.confidence < 1:
            raise ValueError(f"confidence must be between 0 and 1, got {self.confidence}")


@dataclass(frozen=True)
class Interval:
    """A point estimate with its bootstrap percentile interval."""

    mean: float
    low: float
    high: float


@dataclass(frozen=True)
class Spread:
    """How far the per-run means lie apart; std is the sample standard deviation."""

    min: float
    max: float
    std: float


def _as_runs(samples_by_run: Sequence[Sequence[float]]) -> list[np.ndarray]:
    """Each run's samples, sorted: the bootstrap draws by index, so sorting makes an
    interval independent of the order the trials finished in."""
    runs = [np.asarray(samples, dtype=float) for samples in samples_by_run]
    if not runs:
        raise ValueError("an interval needs at least one run")
    if any(run.ndim != 1 or run.size == 0 for run in runs):
        raise ValueError("every run needs at least one sample, as a flat sequence")
    return [np.sort(run) for run in runs]


def run_means(samples_by_run: Sequence[Sequence[float]]) -> np.ndarray:
    """Each run's mean sample."""
    return np.array([run.mean() for run in _as_runs(samples_by_run)])


def hierarchical_interval(
    samples_by_run: Sequence[Sequence[float]], config: BootstrapConfig | None = None
) -> Interval:
    """The mean of the per-run means with its two-level bootstrap interval."""
    config = config or BootstrapConfig()
    runs = _as_runs(samples_by_run)
    rng = np.random.default_rng(config.seed)
    run_count = len(runs)
    chosen = rng.integers(0, run_count, size=(config.resamples, run_count))
    # Every run's trials resampled for every (resample, slot); each slot keeps the one its
    # chosen run gives. Drawing all runs keeps the arrays rectangular per run.
    slot_means = np.empty((config.resamples, run_count))
    for index, run in enumerate(runs):
        draws = rng.integers(0, run.size, size=(config.resamples, run_count, run.size))
        means = run[draws].mean(axis=2)
        slot_means = np.where(chosen == index, means, slot_means)
    statistics = slot_means.mean(axis=1)
    tail = (1 - config.confidence) / 2
    low, high = np.quantile(statistics, [tail, 1 - tail])
    return Interval(mean=float(run_means(runs).mean()), low=float(low), high=float(high))


def run_spread(samples_by_run: Sequence[Sequence[float]]) -> Spread | None:
    """Min, max and std of the per-run means; None for a single run."""
    means = run_means(samples_by_run)
    if means.size < 2:
        return None
    return Spread(min=float(means.min()), max=float(means.max()), std=float(means.std(ddof=1)))
