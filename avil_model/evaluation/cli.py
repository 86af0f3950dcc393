"""`avil-eval`: AVIL against the paper's baseline across the simulated grid.

avil-eval runs/tg/checkpoint --output eval/tg             # the paper's grid, 5 trials each
avil-eval --output eval/baseline                          # the baseline alone
avil-eval runs/tg/checkpoint --output eval/quick --trials 1 --bowl TG --food granular
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from avil_model.errors import TrainingInputError
from avil_model.evaluation.grid import METHODS, GridSpec
from avil_model.evaluation.report import write_report
from avil_model.evaluation.rollout import RolloutConfig
from avil_model.evaluation.runner import EvaluationConfig, run_evaluation
from avil_model.training.trained_conditions import trained_conditions
from collector.recording import contract

EXIT_BAD_INPUT = 2
_DETECTOR_NOTE = (
    "The baseline's detector is the simulation's exact bowl box: the baseline's best case."
)


def parse_config(argv: Sequence[str] | None = None) -> EvaluationConfig:
    parser = argparse.ArgumentParser(prog="avil-eval", description=__doc__.split("\n")[0])
    parser.add_argument("checkpoint", type=Path, nargs="?", help="an avil-train checkpoint folder")
    parser.add_argument("--output", type=Path, required=True, help="folder for results + report")
    parser.add_argument("--trials", type=int, default=GridSpec.trials, help="trials per condition")
    parser.add_argument("--workers", type=int, default=2, help="parallel worker processes")
    parser.add_argument("--method", action="append", choices=METHODS, help="default: both")
    for name in contract.CONDITION_KEYS:
        parser.add_argument(f"--{name}", action="append", default=[], help=f"only this {name}")
    parser.add_argument("--no-distractor-test", action="store_true")
    parser.add_argument(
        "--free-bowl", action="store_true", help="a free bowl the spoon can push, not a fixed one"
    )
    parser.add_argument("--seed", type=int, default=0, help="base seed of the trial scenes")
    parser.add_argument("--timeout-s", type=float, default=RolloutConfig.timeout_s)
    parser.add_argument(
        "--save-rollouts",
        type=int,
        default=0,
        metavar="N",
        help="image strips of the first N trials of each method, in OUTPUT/rollouts/",
    )
    args = parser.parse_args(argv)
    methods = tuple(args.method or (METHODS if args.checkpoint else ("baseline",)))
    return EvaluationConfig(
        output=args.output,
        checkpoint=args.checkpoint,
        grid=GridSpec(
            methods=methods,
            bowls=tuple(args.bowl),
            foods=tuple(args.food),
            positions=tuple(args.position),
            trials=args.trials,
            distractor_test=not args.no_distractor_test,
            base_seed=args.seed,
            bowl_fixed=not args.free_bowl,
        ),
        rollout=RolloutConfig(timeout_s=args.timeout_s),
        workers=args.workers,
        rollout_strips=args.save_rollouts,
    )


def evaluate(config: EvaluationConfig) -> dict:
    """Run (or resume) the grid and write the report beside the results."""
    trained = trained_conditions(config.checkpoint) if config.checkpoint else {}
    rows = run_evaluation(config)
    return write_report(rows, trained, config.output, [_DETECTOR_NOTE])


def main(argv: Sequence[str] | None = None) -> int:
    try:
        config = parse_config(argv)
        summary = evaluate(config)
    except (TrainingInputError, ValueError, OSError) as error:
        print(f"avil-eval: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(config.output / "report.md")
    for method, score in summary["mean_score"].items():
        print(f"{method}: mean success {score:.2f}" if score is not None else f"{method}: -")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
