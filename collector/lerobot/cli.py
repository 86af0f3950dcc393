"""The `export-lerobot` subcommand of `avil-recordings`: its options, and the call.

The exporter's modules load only when the subcommand runs: pyarrow, pandas and PyAV are the
`lerobot` extra, and the other subcommands do without them.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from collector.recording import contract

PROGRAM = "avil-recordings export-lerobot"


def add_export_parser(commands: Any) -> None:
    """Add `export-lerobot` to the subcommands of an argparse parser."""
    export = commands.add_parser(
        "export-lerobot",
        help="write recordings as a LeRobot dataset (format v3.0)",
        description=(
            "Write the recordings of a folder as one LeRobot dataset (format v3.0): an episode "
            "per recording, observation.state the joint positions, action the next frame's, "
            "the camera as MP4 at the recordings' exact rate, one task per condition."
        ),
    )
    export.add_argument(
        "folder",
        nargs="?",
        type=Path,
        default=contract.DEFAULT_RECORDINGS_DIR,
        help="the recordings folder (default: %(default)s)",
    )
    export.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="DATASET",
        help="the dataset folder to write; it must not exist unless --overwrite",
    )
    for option, noun in (("--bowl", "bowl"), ("--food", "food"), ("--position", "position")):
        export.add_argument(
            option,
            action="append",
            default=[],
            metavar=noun.upper(),
            help=f"keep only the episodes of this {noun} (repeatable; default: every {noun})",
        )
    export.add_argument(
        "--verified-labels",
        action="store_true",
        help="keep only episodes with at least one frame whose labels were verified in the "
        "labeler (its store in the recordings folder)",
    )
    export.add_argument(
        "--min-score",
        type=float,
        default=None,
        metavar="X",
        help="keep only episodes scored at least X (the operator's override where given); "
        "unscored episodes are then left out (default: any score, or none)",
    )
    export.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an existing dataset (or empty folder) at --output",
    )
    export.add_argument("--no-progress", action="store_true", help="no progress bars")
    export.set_defaults(command=_export)


def _export(arguments: argparse.Namespace) -> int:
    try:
        from collector.lerobot.export import ExportConfig, export_lerobot
        from collector.lerobot.selection import EpisodeFilter
    except ModuleNotFoundError as error:
        raise ValueError(f"{PROGRAM} needs {error.name}: pip install 'avil[lerobot]'") from error
    config = ExportConfig(
        recordings=arguments.folder,
        output=arguments.output,
        episode_filter=EpisodeFilter(
            bowls=tuple(arguments.bowl),
            foods=tuple(arguments.food),
            positions=tuple(arguments.position),
            verified_labels=arguments.verified_labels,
            min_score=arguments.min_score,
        ),
        overwrite=arguments.overwrite,
    )
    try:
        result = export_lerobot(config, progress=not arguments.no_progress)
    except KeyboardInterrupt:
        print(f"{PROGRAM}: interrupted; nothing written to {arguments.output}")
        return 130
    print(
        f"{result.output}: LeRobot dataset v3.0, {result.episodes} episode(s), "
        f"{result.frames} frames, {len(result.tasks)} task(s)"
    )
    return 0
