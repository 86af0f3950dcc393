"""Evaluation throughput: scored episodes per minute with 1 and 2 worker processes.

Runs baseline trials of the default grid (TG/PM bowls, granular food, P1-P3) through
`run_evaluation`, the code `avil-eval` runs, into a temporary folder, and projects the wall
time of the paper's default grid (2 methods x 39 scenes x 5 trials) from the 2-worker rate.
An AVIL trial also renders the camera and runs the network each frame, so pass a checkpoint
folder to time AVIL trials instead: `python bench/bench_eval_episodes.py [CHECKPOINT]`.
Run on an otherwise idle machine.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from avil_model.evaluation.grid import GridSpec, build_grid
from avil_model.evaluation.runner import EvaluationConfig, run_evaluation


def episodes_per_minute(workers: int, checkpoint: Path | None) -> float:
    grid = GridSpec(
        methods=("avil",) if checkpoint else ("baseline",),
        bowls=("TG", "PM"),
        foods=("granular",),
        trials=1,
        distractor_test=False,
        base_seed=workers,
    )
    with tempfile.TemporaryDirectory() as folder:
        config = EvaluationConfig(
            output=Path(folder), checkpoint=checkpoint, grid=grid, workers=workers
        )
        start_s = time.perf_counter()
        rows = run_evaluation(config)
        elapsed_s = time.perf_counter() - start_s
    return len(rows) / elapsed_s * 60


def main() -> None:
    checkpoint = Path(sys.argv[1]) if len(sys.argv) > 1 else None
    method = "avil" if checkpoint else "baseline"
    rates = {workers: episodes_per_minute(workers, checkpoint) for workers in (1, 2)}
    for workers, rate in rates.items():
        print(f"{method}, {workers} worker(s): {rate:.1f} episodes/min")
    grid_trials = len(build_grid(GridSpec()))
    print(
        f"{method} episodes/min: 1 worker {rates[1]:.1f}, 2 workers {rates[2]:.1f}; "
        f"default grid ({grid_trials} trials) at this rate: {grid_trials / rates[2]:.0f} min"
    )


if __name__ == "__main__":
    main()
