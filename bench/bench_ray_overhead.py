"""Ray's overhead: the same small baseline grid on the local pool and on a local Ray.

Runs 8 baseline trials (TG and PM bowls, granular food, P1 and P2, 2 trials each) through
`run_evaluation`, the code `avil-eval` runs, once on the local pool of 2 worker processes
and once on a Ray instance of 2 CPUs started here, alternating for `ROUNDS` rounds so a
change in the machine's load hits both, and prints each backend's best wall time, whether
the rows agree, and Ray's overhead last. Ray's own start-up is timed apart; each backend's
wall time includes starting its workers. Needs `pip install 'avil[ray]'`. Run on an otherwise
idle machine: `python bench/bench_ray_overhead.py`.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from avil_model.evaluation.grid import GridSpec
from avil_model.evaluation.runner import EvaluationConfig, run_evaluation

GRID = GridSpec(
    methods=("baseline",),
    bowls=("TG", "PM"),
    foods=("granular",),
    positions=("P1", "P2"),
    trials=2,
    distractor_test=False,
)
WORKERS = 2
ROUNDS = 2


def timed_rows(ray_address: str | None) -> tuple[float, list[dict]]:
    """Wall time (s) and rows of the grid, on the local pool or on Ray."""
    with tempfile.TemporaryDirectory() as folder:
        config = EvaluationConfig(
            output=Path(folder), grid=GRID, workers=WORKERS, ray_address=ray_address
        )
        start_s = time.perf_counter()
        rows = run_evaluation(config)
        return time.perf_counter() - start_s, rows


def main() -> None:
    import ray

    start_s = time.perf_counter()
    ray.init(num_cpus=WORKERS, include_dashboard=False)
    ray_start_s = time.perf_counter() - start_s
    local_times_s, ray_times_s = [], []
    try:
        for _ in range(ROUNDS):
            local_s, local_rows = timed_rows(None)
            ray_s, ray_rows = timed_rows("auto")  # the connection made above is used
            local_times_s.append(local_s)
            ray_times_s.append(ray_s)
    finally:
        ray.shutdown()
    local_s, ray_s = min(local_times_s), min(ray_times_s)
    print(f"{len(local_rows)} baseline trials, {WORKERS} workers, best of {ROUNDS} rounds")
    print(f"local pool: {local_s:.1f} s ({', '.join(f'{t:.1f}' for t in local_times_s)})")
    print(
        f"Ray ({WORKERS} CPUs, start-up {ray_start_s:.1f} s apart): {ray_s:.1f} s "
        f"({', '.join(f'{t:.1f}' for t in ray_times_s)})"
    )
    print(f"rows identical: {local_rows == ray_rows}")
    print(f"Ray's overhead: {(ray_s - local_s) / local_s * 100:+.0f} % of the local pool's time")


if __name__ == "__main__":
    main()
