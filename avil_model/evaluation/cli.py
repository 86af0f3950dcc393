"""`avil-eval`: AVIL against the paper's baseline across the simulated grid.

avil-eval runs/tg/checkpoint --output eval/tg             # the paper's grid, 5 trials each
avil-eval --output eval/baseline                          # the baseline alone
avil-eval runs/tg/checkpoint --output eval/quick --trials 1 --bowl TG --food granular
avil-eval --combine eval/seed-0 eval/seed-1 eval/seed-2 --output eval/seeds   # one report
avil-eval runs/tg/checkpoint --output eval/tg --ray auto  # on the Ray cluster of this head
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from avil_model.errors import TrainingInputError
from avil_model.evaluation.grid import METHODS, GridSpec
from avil_model.evaluation.report import format_interval, write_report
from avil_model.evaluation.rollout import RolloutConfig
from avil_model.evaluation.runner import EvaluationConfig, run_evaluation
from avil_model.evaluation.runs import load_runs, load_trained_conditions, tag_run, union_conditions
from avil_model.training.trained_conditions import positions_near_training, trained_conditions
from collector.executor import ExecutorError
from collector.recording import contract

EXIT_BAD_INPUT = 2
_DETECTOR_NOTE = (
    "The baseline's detector is the simulation's exact bowl box: the baseline's best case."
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="avil-eval", description=__doc__.split("\n")[0])
    parser.add_argument("checkpoint", type=Path, nargs="?", help="an avil-train checkpoint folder")
    parser.add_argument(
        "--combine",
        type=Path,
        nargs="+",
        metavar="EVAL",
        help="write one report over these evaluation folders (one training each) instead",
    )
    parser.add_argument("--output", type=Path, required=True, help="folder for results + report")
    parser.add_argument("--trials", type=int, default=GridSpec.trials, help="trials per condition")
    parser.add_argument("--workers", type=int, default=2, help="parallel worker processes")
    parser.add_argument(
        "--ray", metavar="ADDRESS", help="run the trials on a Ray cluster: auto or HEAD:PORT"
    )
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
    return parser


def config_from_args(args: argparse.Namespace) -> EvaluationConfig:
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
        ray_address=args.ray,
        rollout_strips=args.save_rollouts,
    )


def evaluate(config: EvaluationConfig, run: str | None = None) -> dict:
    """Run (or resume) the grid and write the report beside the results: one run, named
    `run` or after the output folder."""
    trained = trained_conditions(config.checkpoint) if config.checkpoint else {}
    if trained:
        near = positions_near_training(
            trained[contract.SCENE_KEY_PLACED_BOWL_XY], config.grid.conditions.positions_m
        )
        position = contract.SCENE_KEY_POSITION
        trained[position] = sorted({*trained[position], *near})
    rows = tag_run(run_evaluation(config), run or config.output.name)
    return write_report(rows, trained, config.output, [_DETECTOR_NOTE])


def combine(runs: dict[str, Path], output: Path) -> dict:
    """One report in `output` over several evaluation folders, by run name; the zero-shot
    flags follow the training conditions their report.json files record."""
    rows = load_runs(runs)
    trained = union_conditions([load_trained_conditions(folder) for folder in runs.values()])
    return write_report(rows, trained, output, [_DETECTOR_NOTE])


def _combined_runs(args: argparse.Namespace) -> dict[str, Path]:
    if args.checkpoint is not None:
        raise ValueError(f"{args.checkpoint}: --combine reads finished evaluations, no checkpoint")
    resolved = [folder.resolve() for folder in args.combine]
    for folder, path in zip(args.combine, resolved, strict=True):
        if resolved.count(path) > 1:
            raise ValueError(f"{folder}: given twice; each run is one evaluation folder")
    if args.output.resolve() in resolved:
        raise ValueError(f"{args.output}: --output would overwrite the report of a combined run")
    return {str(folder): folder for folder in args.combine}


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        if args.combine:
            summary = combine(_combined_runs(args), args.output)
        else:
            summary = evaluate(config_from_args(args))
    except (TrainingInputError, ExecutorError, ValueError, OSError) as error:
        print(f"avil-eval: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(args.output / "report.md")
    for method, interval in summary["overall"]["means"].items():
        print(f"{method}: mean success {format_interval(interval)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
