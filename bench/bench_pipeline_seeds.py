"""Wall time of the pipeline over several seeds, from nothing to the combined report.

Takes `avil-pipeline`'s own arguments, refuses an output folder that already holds
anything (the pipeline resumes, so a second run would time only what is missing), runs
every seed's demos, labels, training and evaluation, and prints each seed's step times,
then the whole wall time last. The figure in BENCHMARKS.md:
`python bench/bench_pipeline_seeds.py --output OUT --seeds 0 1 2 --trials 2 --threads 2`
on an otherwise idle machine.
"""

from __future__ import annotations

import json
import sys
import time

from avil_model.pipeline.cli import parse_config
from avil_model.pipeline.pipeline import RECORD_FILE, run_pipeline


def main() -> None:
    config = parse_config(sys.argv[1:])
    if config.output.exists() and any(config.output.iterdir()):
        sys.exit(f"{config.output}: not empty; give a new folder to time a whole run")
    start_s = time.perf_counter()
    record = run_pipeline(config)
    elapsed_s = time.perf_counter() - start_s
    for seed in config.seeds:
        timings_s = json.loads((config.seed_folder(seed) / RECORD_FILE).read_text())["timings_s"]
        steps = ", ".join(f"{step} {s / 60:.1f} min" for step, s in timings_s.items())
        print(f"seed {seed}: {steps}")
    means = ", ".join(
        f"{method} {interval['mean']:.2f} [{interval['low']:.2f}, {interval['high']:.2f}]"
        for method, interval in record["mean_score"].items()
    )
    print(f"grid mean over the seeds: {means}")
    seeds = " ".join(str(seed) for seed in config.seeds)
    print(
        f"pipeline, seeds {seeds}, {config.grid.trials} trials per condition: "
        f"{elapsed_s / 60:.1f} min"
    )


if __name__ == "__main__":
    main()
