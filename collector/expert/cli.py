"""`avil-demos`: make scripted-expert demonstrations headless, over named conditions.

    avil-demos recordings/ --episodes 15 --bowls TG --foods granular --positions P1 P2 P3
    avil-demos recordings/ --episodes 30 --region            # bowls over the table region
    avil-demos recordings/ --conditions lab.toml --bowls soup_bowl --positions near_left
    avil-demos recordings/ --episodes 300 --ray auto         # on the Ray cluster of this head

A thin layer over `collector.expert.demos.make_demos`. Prints the score distribution per
condition and writes it beside the recordings. Exit codes: 0 success, 2 bad input (one
line on stderr, no traceback), 130 stopped by Ctrl-C (finished episodes are kept).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from collector.executor import ExecutorConfig, ExecutorError
from collector.expert.demos import (
    SUMMARY_FILE,
    DemosConfig,
    DemosSummary,
    make_demos,
)
from collector.expert.region_arguments import add_region_arguments, region_from_arguments
from collector.expert.scripted_expert import ExpertConfig
from collector.recording import contract
from collector.recording.stop_signals import handle_stop_signals
from collector.recording.types import RecordingError
from collector.sim.condition_file import add_conditions_argument, conditions_from_file

PROGRAM = "avil-demos"


def main(argv: Sequence[str] | None = None) -> int:
    arguments = _parser().parse_args(argv)
    try:
        config = DemosConfig(
            folder=arguments.folder,
            episodes=arguments.episodes,
            bowls=tuple(arguments.bowls),
            foods=tuple(arguments.foods),
            positions=tuple(arguments.positions),
            distractors=arguments.distractors,
            seed=arguments.seed,
            jitter_m=arguments.jitter_m,
            expert=ExpertConfig(
                still_s=arguments.still_s, hold_s=arguments.hold_s, push_rad=arguments.push_rad
            ),
            region=region_from_arguments(arguments),
            region_layout=arguments.region_layout,
            lattice_spacing_m=arguments.lattice_spacing_m,
            distractor_set=arguments.distractor_set,
            conditions=conditions_from_file(arguments.conditions),
        )
        executor = ExecutorConfig(workers=arguments.workers, ray_address=arguments.ray)
        with handle_stop_signals():
            summary = make_demos(config, progress=not arguments.quiet, executor=executor)
    except (RecordingError, ExecutorError, OSError, ValueError) as error:
        print(f"{PROGRAM}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"{PROGRAM}: stopped; finished episodes are kept, summary in "
            f"{arguments.folder / SUMMARY_FILE}",
            file=sys.stderr,
        )
        return 130
    print(format_summary(summary))
    return 0


def format_summary(summary: DemosSummary) -> str:
    """The score distribution as a table, one line per condition and one for all."""
    lines = [f"{'condition':<32} {'n':>3} {'=1':>4} {'=0.7':>5} {'=0':>4} {'mean':>5} {'spoon':>6}"]
    rows = [*summary.by_condition.items(), ("all", summary.overall)]
    for label, distribution in rows:
        counts = distribution.score_counts
        lines.append(
            f"{label:<32} {distribution.episodes:>3} {counts['1']:>4} {counts['0.7']:>5} "
            f"{counts['0']:>4} {distribution.mean_score:>5.2f} {distribution.mean_in_spoon:>6.1f}"
        )
    recovered = [result for result in summary.recovered if result.problem is None]
    left = [result for result in summary.recovered if result.problem is not None]
    if recovered:
        lines.append(f"recovered {len(recovered)} partial file(s) first")
    lines.extend(f"left in place: {result.problem}" for result in left)
    lines.append(
        f"{len(summary.episodes)} episode(s) in {summary.folder}; summary in {SUMMARY_FILE}"
    )
    return "\n".join(lines)


def _parser() -> argparse.ArgumentParser:
    defaults = DemosConfig(folder=contract.DEFAULT_RECORDINGS_DIR)
    parser = argparse.ArgumentParser(
        prog=PROGRAM,
        description=__doc__.splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "folder", nargs="?", type=Path, default=defaults.folder, help="the recordings folder"
    )
    parser.add_argument("--episodes", type=int, default=defaults.episodes, help="episodes to make")
    parser.add_argument(
        "--bowls", nargs="+", default=list(defaults.bowls), metavar="BOWL", help="bowl names"
    )
    parser.add_argument(
        "--foods", nargs="+", default=list(defaults.foods), metavar="FOOD", help="food names"
    )
    parser.add_argument(
        "--positions",
        nargs="+",
        default=list(defaults.positions),
        metavar="POSITION",
        help="named bowl positions (ignored with --region)",
    )
    add_conditions_argument(parser)
    add_region_arguments(parser, defaults.region_layout, defaults.lattice_spacing_m)
    parser.add_argument("--distractors", default=defaults.distractors, help="off, on or both")
    parser.add_argument(
        "--distractor-set", default=defaults.distractor_set, help="the props placed"
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=defaults.seed,
        help="episode i uses scene seed SEED + i; the region's points are drawn from it",
    )
    parser.add_argument(
        "--jitter-m", type=float, default=defaults.jitter_m, help="bowl placement jitter (± m)"
    )
    parser.add_argument(
        "--still-s", type=float, default=defaults.expert.still_s, help="still start (s)"
    )
    parser.add_argument(
        "--hold-s", type=float, default=defaults.expert.hold_s, help="hold before scoring (s)"
    )
    parser.add_argument(
        "--push-rad",
        type=float,
        default=defaults.expert.push_rad,
        help="std of the white pushes on the servos the expert corrects (rad); 0: none",
    )
    parser.add_argument(
        "--workers", type=int, default=1, help="local worker processes (default: this one)"
    )
    parser.add_argument(
        "--ray", metavar="ADDRESS", help="record on a Ray cluster: auto or HEAD:PORT"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser
