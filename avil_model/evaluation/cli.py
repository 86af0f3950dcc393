"""`avil-eval`: AVIL against the paper's baseline across the simulated grid.

avil-eval runs/tg/checkpoint --output eval/tg             # the paper's grid, 5 trials each
avil-eval --output eval/baseline                          # the baseline alone
avil-eval runs/tg/checkpoint --output eval/quick --trials 1 --bowl TG --food granular
avil-eval runs/tg/checkpoint --output eval/map --sweep positions --trials 2   # over the table
avil-eval runs/tg/checkpoint --output eval/sizes --sweep bowl-size --bowl PM
avil-eval runs/lab/checkpoint --output eval/lab --conditions lab.toml --bowl soup_bowl
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path

from avil_model.errors import TrainingInputError
from avil_model.evaluation.grid import METHODS, GridSpec
from avil_model.evaluation.report import write_report
from avil_model.evaluation.rollout import RolloutConfig
from avil_model.evaluation.runner import EvaluationConfig, run_evaluation
from avil_model.evaluation.sweep_report import SWEEP_MD, write_sweep_report
from avil_model.evaluation.sweeps import (
    DEFAULT_DIAMETERS_M,
    DEFAULT_STEP_M,
    SWEEPS,
    SweepTarget,
    sweep_grid,
)
from avil_model.training.trained_conditions import positions_near_training, trained_conditions
from collector.recording import contract
from collector.sim.condition_file import conditions_from_file

EXIT_BAD_INPUT = 2
_DETECTOR_NOTE = (
    "The baseline's detector is the simulation's exact bowl box: the baseline's best case."
)


def parse_config(argv: Sequence[str] | None = None) -> tuple[EvaluationConfig, str | None]:
    """The evaluation to run, and the sweep it is (None: the grid)."""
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
        "--conditions", type=Path, help="a TOML file of the lab's own bowls, foods, positions"
    )
    parser.add_argument(
        "--sweep", help=f"one of {', '.join(SWEEPS)}: one bowl and food over the table or sizes"
    )
    parser.add_argument(
        "--sweep-step-m", type=float, default=DEFAULT_STEP_M, help="positions sweep grid step"
    )
    parser.add_argument(
        "--sweep-diameters-m",
        default=DEFAULT_DIAMETERS_M,
        metavar="LOW:HIGH:STEP",
        help="bowl-size sweep top diameters, both ends included",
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
    conditions = conditions_from_file(args.conditions)
    if args.sweep is None:
        grid = GridSpec(
            methods=methods,
            bowls=tuple(args.bowl),
            foods=tuple(args.food),
            positions=tuple(args.position),
            trials=args.trials,
            distractor_test=not args.no_distractor_test,
            base_seed=args.seed,
            conditions=conditions,
        )
    else:
        grid = _sweep_grid(args, SweepTarget(methods=methods, conditions=conditions))
    config = EvaluationConfig(
        output=args.output,
        checkpoint=args.checkpoint,
        grid=grid,
        rollout=RolloutConfig(timeout_s=args.timeout_s),
        workers=args.workers,
        rollout_strips=args.save_rollouts,
    )
    return config, args.sweep


def _sweep_grid(args: argparse.Namespace, target: SweepTarget) -> GridSpec:
    """The sweep's grid; one --bowl, --food (and --position for bowl-size) pick what it runs."""
    picked = {}
    for name in contract.CONDITION_KEYS:
        values = getattr(args, name)
        if len(values) > 1 or (values and (args.sweep, name) == ("positions", "position")):
            raise ValueError(f"--sweep {args.sweep} takes at most one --{name}, got {values}")
        if values:
            picked[name] = values[0]
    target = dataclasses.replace(target, **picked, trials=args.trials, base_seed=args.seed)
    return sweep_grid(args.sweep, target, args.sweep_step_m, args.sweep_diameters_m)


def evaluate(config: EvaluationConfig) -> dict:
    """Run (or resume) the grid and write the report beside the results."""
    trained = trained_conditions(config.checkpoint) if config.checkpoint else {}
    if trained:
        near = positions_near_training(
            trained[contract.SCENE_KEY_PLACED_BOWL_XY], config.grid.conditions.positions_m
        )
        position = contract.SCENE_KEY_POSITION
        trained[position] = sorted({*trained[position], *near})
    rows = run_evaluation(config)
    return write_report(rows, trained, config.output, [_DETECTOR_NOTE])


def evaluate_sweep(config: EvaluationConfig, sweep: str) -> dict:
    """Run (or resume) a sweep's grid and write the sweep report beside the results."""
    trained = trained_conditions(config.checkpoint) if config.checkpoint else {}
    rows = run_evaluation(config)
    return write_sweep_report(sweep, rows, config.grid.conditions, trained, config.output)


def main(argv: Sequence[str] | None = None) -> int:
    try:
        config, sweep = parse_config(argv)
        summary = evaluate(config) if sweep is None else evaluate_sweep(config, sweep)
    except (TrainingInputError, ValueError, OSError) as error:
        print(f"avil-eval: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if sweep is not None:
        print(config.output / SWEEP_MD)
        for region, figures in summary.get("goal", {}).items():
            for method, figure in figures.items():
                print(f"{method} {region}: mean success {_format(figure['mean'])}")
        return 0
    print(config.output / "report.md")
    for method, score in summary["mean_score"].items():
        print(f"{method}: mean success {_format(score)}")
    return 0


def _format(score: float | None) -> str:
    return "-" if score is None else f"{score:.2f}"


if __name__ == "__main__":
    raise SystemExit(main())
