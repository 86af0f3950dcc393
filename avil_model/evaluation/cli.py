"""`avil-eval`: AVIL, the paper's baseline and policies of your own across the simulated grid.

avil-eval runs/tg/checkpoint --output eval/tg             # the paper's grid, 5 trials each
avil-eval --output eval/baseline                          # the baseline alone
avil-eval runs/tg/checkpoint --output eval/quick --trials 1 --bowl TG --food granular
avil-eval --combine eval/seed-0 eval/seed-1 eval/seed-2 --output eval/seeds   # one report
avil-eval runs/tg/checkpoint --output eval/map --sweep positions --trials 2   # over the table
avil-eval runs/tg/checkpoint --output eval/sizes --sweep bowl-size --bowl PM
avil-eval --combine map/seed-0 map/seed-1 map/seed-2 --output map/seeds  # sweeps over trainings
avil-eval runs/lab/checkpoint --output eval/lab --conditions lab.toml --bowl soup_bowl
avil-eval runs/tg/checkpoint --output eval/tg --ray auto  # on the Ray cluster of this head
avil-eval --output eval/mine --policy mylab.policies:make_policy --policy-option weights=w.pt
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path

from avil_model.errors import TrainingInputError
from avil_model.evaluation.grid import METHODS, GridSpec
from avil_model.evaluation.policy_factory import PolicyFactory, parse_options
from avil_model.evaluation.report import format_interval, write_report
from avil_model.evaluation.rollout import RolloutConfig
from avil_model.evaluation.runner import EvaluationConfig, run_evaluation
from avil_model.evaluation.runs import load_runs, load_trained_conditions, tag_run, union_conditions
from avil_model.evaluation.sweep_report import SWEEP_MD, write_sweep_report
from avil_model.evaluation.sweep_runs import combine_sweeps, is_sweep_folder
from avil_model.evaluation.sweeps import (
    DEFAULT_DIAMETERS_M,
    DEFAULT_STEP_M,
    SWEEPS,
    SweepTarget,
    sweep_grid,
)
from avil_model.training.trained_conditions import positions_near_training, trained_conditions
from collector.executor import ExecutorError
from collector.recording import contract
from collector.sim.condition_file import add_conditions_argument, conditions_from_file

EXIT_BAD_INPUT = 2
_DETECTOR_NOTE = (
    "The baseline's detector is the simulation's exact bowl box: the baseline's best case."
)


def add_grid_selection_arguments(parser: argparse.ArgumentParser) -> None:
    """`--bowl`, `--food`, `--position` (each repeatable) and `--no-distractor-test`: which
    part of the grid runs; `avil-eval` and `avil-pipeline` share them."""
    for name in contract.CONDITION_KEYS:
        parser.add_argument(
            f"--{name}",
            action="append",
            default=[],
            help=f"only this {name} (repeatable); default: every {name} of the condition set",
        )
    parser.add_argument(
        "--no-distractor-test",
        action="store_true",
        help="skip the distractor test (TG at P1, each food, without and with distractors)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="avil-eval",
        description=__doc__.split("\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("checkpoint", type=Path, nargs="?", help="an avil-train checkpoint folder")
    parser.add_argument(
        "--combine",
        type=Path,
        nargs="+",
        metavar="EVAL",
        help="write one report over these evaluation folders (one training each) instead; "
        "sweep folders (avil-eval --sweep) give one sweep report over the trainings",
    )
    parser.add_argument("--output", type=Path, required=True, help="folder for results + report")
    parser.add_argument("--trials", type=int, default=GridSpec.trials, help="trials per condition")
    parser.add_argument("--workers", type=int, default=2, help="parallel worker processes")
    parser.add_argument(
        "--ray", metavar="ADDRESS", help="run the trials on a Ray cluster: auto or HEAD:PORT"
    )
    parser.add_argument(
        "--method",
        action="append",
        choices=METHODS,
        help="only this method (repeatable); default: both with a checkpoint, the baseline without",
    )
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="MODULE:FACTORY",
        help="also evaluate the policy this factory returns (repeatable), e.g. "
        "avil_model.evaluation.nearest_demo_policy:make_policy; the interface: "
        "avil_model/evaluation/policy_factory.py",
    )
    parser.add_argument(
        "--policy-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a keyword argument (a string) for every --policy factory (repeatable)",
    )
    add_grid_selection_arguments(parser)
    add_conditions_argument(parser)
    parser.add_argument(
        "--sweep",
        help=f"one of {', '.join(SWEEPS)}: one bowl and food moved over the table or scaled in "
        "size, instead of the grid",
    )
    parser.add_argument(
        "--sweep-step-m", type=float, default=DEFAULT_STEP_M, help="positions sweep: grid step"
    )
    parser.add_argument(
        "--sweep-diameters-m",
        default=DEFAULT_DIAMETERS_M,
        metavar="LOW:HIGH:STEP",
        help="bowl-size sweep: top diameters, both ends included",
    )
    parser.add_argument(
        "--free-bowl", action="store_true", help="a free bowl the spoon can push, not a fixed one"
    )
    parser.add_argument("--seed", type=int, default=0, help="base seed of the trial scenes")
    parser.add_argument(
        "--timeout-s",
        type=float,
        default=RolloutConfig.timeout_s,
        help="a trial not lifted and held by then scores 0 (simulated seconds)",
    )
    parser.add_argument(
        "--save-rollouts",
        type=int,
        default=0,
        metavar="N",
        help="image strips of the first N trials of each method, in OUTPUT/rollouts/",
    )
    return parser


def policies_from_args(args: argparse.Namespace) -> dict[str, PolicyFactory]:
    """The `--policy` factories by method name, each called once here to check it."""
    options = parse_options(args.policy_option)
    if options and not args.policy:
        raise ValueError("--policy-option: give the --policy it is for")
    policies: dict[str, PolicyFactory] = {}
    for path in args.policy:
        factory = PolicyFactory(path, options)
        name = factory.method_name(factory.load())
        if name in policies:
            raise ValueError(f"--policy {path}: method name {name!r} is taken by another --policy")
        policies[name] = factory
    return policies


def config_from_args(args: argparse.Namespace) -> EvaluationConfig:
    """The evaluation the arguments name: the grid, or the sweep of `--sweep`."""
    policies = policies_from_args(args)
    methods = tuple(args.method or (METHODS if args.checkpoint else ("baseline",)))
    methods += tuple(policies)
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
            bowl_fixed=not args.free_bowl,
            conditions=conditions,
        )
    else:
        grid = _sweep_grid(args, SweepTarget(methods=methods, conditions=conditions))
        grid = dataclasses.replace(grid, bowl_fixed=not args.free_bowl)
    return EvaluationConfig(
        output=args.output,
        checkpoint=args.checkpoint,
        grid=grid,
        rollout=RolloutConfig(timeout_s=args.timeout_s),
        workers=args.workers,
        ray_address=args.ray,
        rollout_strips=args.save_rollouts,
        policies=policies,
    )


def _sweep_grid(args: argparse.Namespace, target: SweepTarget) -> GridSpec:
    """The sweep's grid; one --bowl, --food (and --position for bowl-size) pick what it runs."""
    picked = {}
    for name in contract.CONDITION_KEYS:
        values = getattr(args, name)
        if values and (args.sweep, name) == ("positions", "position"):
            raise ValueError("--sweep positions moves the bowl over the table: no --position")
        if len(values) > 1:
            raise ValueError(f"--sweep {args.sweep} takes at most one --{name}, got {values}")
        if values:
            picked[name] = values[0]
    target = dataclasses.replace(target, **picked, trials=args.trials, base_seed=args.seed)
    return sweep_grid(args.sweep, target, args.sweep_step_m, args.sweep_diameters_m)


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


def evaluate_sweep(config: EvaluationConfig, sweep: str) -> dict:
    """Run (or resume) a sweep's grid and write the sweep report beside the results."""
    trained = trained_conditions(config.checkpoint) if config.checkpoint else {}
    rows = run_evaluation(config)
    return write_sweep_report(sweep, rows, config.grid.conditions, trained, config.output)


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
            runs = _combined_runs(args)
            sweeps = [is_sweep_folder(folder) for folder in runs.values()]
            if any(sweeps) and not all(sweeps):
                raise ValueError("--combine takes sweep folders or grid folders, not both")
            if all(sweeps):
                _print_combined_sweep(combine_sweeps(runs, args.output), args.output)
                return 0
            summary = combine(runs, args.output)
        elif args.sweep is not None:
            summary = evaluate_sweep(config_from_args(args), args.sweep)
        else:
            summary = evaluate(config_from_args(args))
    except (TrainingInputError, ExecutorError, ValueError, OSError) as error:
        print(f"avil-eval: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.sweep is not None:
        print(args.output / SWEEP_MD)
        for region, figures in summary.get("goal", {}).items():
            for method, figure in figures.items():
                mean = figure["mean"]
                print(f"{method} {region}: mean success {'-' if mean is None else f'{mean:.2f}'}")
        return 0
    print(args.output / "report.md")
    for method, interval in summary["overall"]["means"].items():
        print(f"{method}: mean success {format_interval(interval)}")
    return 0


def _print_combined_sweep(summary: dict, output: Path) -> None:
    print(output / SWEEP_MD)
    for region, entry in summary.get("goal", {}).items():
        for method in summary["methods"]:
            interval = None if entry is None else entry["means"][method]
            print(f"{method} {region}: mean success {format_interval(interval)}")


if __name__ == "__main__":
    raise SystemExit(main())
