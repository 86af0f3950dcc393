"""Wall time of a positions sweep: the baseline, TG bowl and granular food, 1 trial per point.

Runs the sweep `avil-eval --sweep positions --sweep-step-m 0.15 --trials 1` runs (the same
grid, runner and report) into a temporary folder with 2 workers, and prints the points, the
trials per minute and the wall time last. Run on an otherwise idle machine:
`python bench/bench_sweep.py [STEP_M]`.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from avil_model.evaluation.runner import EvaluationConfig, run_evaluation
from avil_model.evaluation.sweep_report import write_sweep_report
from avil_model.evaluation.sweeps import SweepTarget, positions_sweep


def main() -> None:
    step_m = float(sys.argv[1]) if len(sys.argv) > 1 else 0.15
    grid = positions_sweep(step_m, SweepTarget(methods=("baseline",), trials=1))
    with tempfile.TemporaryDirectory() as folder:
        config = EvaluationConfig(output=Path(folder), grid=grid, workers=2)
        start_s = time.perf_counter()
        rows = run_evaluation(config)
        write_sweep_report("positions", rows, grid.conditions, {}, config.output)
        elapsed_s = time.perf_counter() - start_s
    rate = len(rows) / elapsed_s * 60
    print(f"points: {len(grid.positions)} at {step_m:g} m, trials/min: {rate:.1f}")
    print(f"positions sweep, baseline, step {step_m:g} m, 1 trial, 2 workers: {elapsed_s:.0f} s")


if __name__ == "__main__":
    main()
