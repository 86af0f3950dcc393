"""`avil-pipeline`: expert demos → verified masks → two-stage training → evaluation report.

avil-pipeline --output pipeline                              # the paper's setup
avil-pipeline --output quick --episodes 6 --labeled-frames 300 --epochs 5 --trials 1
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from avil_model.config import TrainConfig
from avil_model.errors import TrainingDiverged, TrainingInputError
from avil_model.evaluation.grid import GridSpec
from avil_model.pipeline.pipeline import PipelineConfig, run_pipeline

EXIT_BAD_INPUT = 2


def parse_config(argv: Sequence[str] | None = None) -> PipelineConfig:
    defaults = PipelineConfig()
    train_defaults = TrainConfig(recordings=Path())
    parser = argparse.ArgumentParser(prog="avil-pipeline", description=__doc__.split("\n")[0])
    parser.add_argument("--output", type=Path, default=defaults.output)
    parser.add_argument("--episodes", type=int, default=defaults.episodes)
    parser.add_argument("--labeled-frames", type=int, default=defaults.labeled_frames)
    parser.add_argument("--epochs", type=int, help="epochs of both training stages")
    parser.add_argument("--trials", type=int, default=GridSpec.trials)
    parser.add_argument("--workers", type=int, default=defaults.workers)
    parser.add_argument("--device", default=train_defaults.device)
    parser.add_argument("--threads", type=int, help="torch CPU threads for training")
    parser.add_argument("--seed", type=int, default=defaults.seed)
    args = parser.parse_args(argv)
    epochs = args.epochs or train_defaults.stage1_epochs
    return PipelineConfig(
        output=args.output,
        episodes=args.episodes,
        labeled_frames=args.labeled_frames,
        train=TrainConfig(
            recordings=Path(),
            stage1_epochs=epochs,
            stage2_epochs=epochs,
            device=args.device,
            threads=args.threads,
        ),
        grid=GridSpec(trials=args.trials),
        workers=args.workers,
        seed=args.seed,
    )


def main(argv: Sequence[str] | None = None) -> int:
    try:
        record = run_pipeline(parse_config(argv))
    except (TrainingInputError, TrainingDiverged, ValueError, OSError) as error:
        print(f"avil-pipeline: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for step, seconds in record["timings_s"].items():
        print(f"{step}: {seconds / 60:.1f} min")
    for method, score in record["mean_score"].items():
        print(f"{method}: mean success {score:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
