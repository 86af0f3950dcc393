"""`avil-contact-sheet`: render every scene condition into one PNG.

    avil-contact-sheet --output sheet.png
    avil-contact-sheet --conditions lab.toml --bowl soup_bowl --bowl TG --position near_left

With `--conditions` the sheet shows the file's bowls, foods, positions and distractor sets
beside the paper's; `--bowl`, `--food`, `--position` and `--distractor-set` (each repeatable)
pick some of them. Exit code 2 on bad input (one line on stderr naming the file or option).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from collector.sim.condition_file import add_conditions_argument, conditions_from_file
from collector.sim.contact_sheet import ContactSheetConfig, make_contact_sheet
from collector.sim.feeding_sim import SETTLE_S
from collector.sim.scene_config import CameraConfig

PROGRAM = "avil-contact-sheet"
_PICKS = ("bowl", "food", "position", "distractor_set")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROGRAM,
        description="Render every bowl × food × position (and a scene per distractor set) "
        "to a PNG.",
    )
    parser.add_argument(
        "--output",
        type=Path,
        default=Path("contact_sheet.png"),
        help="the PNG written (default: %(default)s)",
    )
    parser.add_argument(
        "--width-px",
        type=int,
        default=CameraConfig.width_px,
        help="width of each scene's camera image (default: %(default)s)",
    )
    parser.add_argument(
        "--height-px",
        type=int,
        default=CameraConfig.height_px,
        help="height of each scene's camera image (default: %(default)s)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="scene seed of every scene: bowl jitter, food packing (default: %(default)s)",
    )
    parser.add_argument(
        "--settle-s",
        type=float,
        default=SETTLE_S,
        help="simulated seconds the food settles before each image (default: %(default)s)",
    )
    add_conditions_argument(parser)
    for pick in _PICKS:
        kind = pick.replace("_", " ")
        parser.add_argument(
            f"--{pick.replace('_', '-')}",
            action="append",
            default=[],
            help=f"only this {kind} (repeatable; default: every {kind})",
        )
    return parser


def config_from_arguments(arguments: argparse.Namespace) -> ContactSheetConfig:
    """The sheet the options describe; a bad size, file or name is a one-line ValueError."""
    if arguments.width_px <= 0 or arguments.height_px <= 0:
        raise ValueError("--width-px and --height-px must be positive")
    return ContactSheetConfig(
        output=arguments.output,
        camera=CameraConfig(width_px=arguments.width_px, height_px=arguments.height_px),
        seed=arguments.seed,
        settle_s=arguments.settle_s,
        conditions=conditions_from_file(arguments.conditions),
        bowls=tuple(arguments.bowl),
        foods=tuple(arguments.food),
        positions=tuple(arguments.position),
        distractor_sets=tuple(arguments.distractor_set),
    )


def main(argv: list[str] | None = None) -> int:
    arguments = _parser().parse_args(argv)
    try:
        path = make_contact_sheet(config_from_arguments(arguments))
    except (ValueError, OSError) as error:
        print(f"{PROGRAM}: error: {error}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
