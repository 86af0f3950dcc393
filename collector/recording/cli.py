"""`avil-recordings`: list, show, verify, recover and delete episode recordings.

A thin layer over `catalog`, `reader`, `verify` and `recovery`. Exit codes: 0 success, 1 a
verification failed or something was left undone, 2 bad input (one line on stderr, no
traceback).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from collector.recording import contract
from collector.recording.catalog import RecordingListing, delete_recording, list_recordings
from collector.recording.reader import open_recording
from collector.recording.recovery import recover_folder
from collector.recording.types import RecordingError
from collector.recording.verify import verify_recording

PROGRAM = "avil-recordings"


def main(argv: Sequence[str] | None = None) -> int:
    arguments = _parser().parse_args(argv)
    try:
        return arguments.command(arguments)
    except (RecordingError, OSError, ValueError) as error:
        print(f"{PROGRAM}: error: {error}", file=sys.stderr)
        return 2


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROGRAM, description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(required=True, metavar="COMMAND")
    default_folder = contract.DEFAULT_RECORDINGS_DIR

    listing = commands.add_parser("list", help="recordings in a folder, one line each")
    listing.add_argument("folder", nargs="?", type=Path, default=default_folder)
    listing.set_defaults(command=_list)

    show = commands.add_parser("show", help="everything one recording says about itself")
    show.add_argument("file", type=Path)
    show.set_defaults(command=_show)

    verify = commands.add_parser("verify", help="check a recording against the contract")
    verify.add_argument("file", type=Path)
    verify.set_defaults(command=_verify)

    recover = commands.add_parser("recover", help="turn partial files into recordings")
    recover.add_argument("folder", nargs="?", type=Path, default=default_folder)
    recover.set_defaults(command=_recover)

    delete = commands.add_parser("delete", help="delete one recording")
    delete.add_argument("file", type=Path)
    delete.add_argument("--yes", action="store_true", help="do not ask for confirmation")
    delete.set_defaults(command=_delete)
    return parser


def _list(arguments: argparse.Namespace) -> int:
    listings = list_recordings(arguments.folder)
    print(f"{'file':<32} {'bowl':<4} {'food':<10} {'pos':<4} {'frames':>6} {'dur s':>6}  outcome")
    for listing in listings:
        print(_listing_line(listing))
    print(f"{len(listings)} file(s) in {arguments.folder}")
    return 0


def _listing_line(listing: RecordingListing) -> str:
    name = listing.path.name
    if listing.problem is not None:
        return f"{name:<32} {listing.problem}"
    if listing.outcome is not None:
        outcome = f"score {listing.outcome.effective_score:g}"
        if listing.outcome.score_override is not None:
            outcome += f" (override of {listing.outcome.score:g})"
    elif listing.recovered:
        outcome = "recovered"
    elif listing.end_status == contract.END_STATUS_INTERRUPTED:
        outcome = "interrupted"
    else:
        outcome = "unscored"
    return (
        f"{name:<32} {listing.bowl or '?':<4} {listing.food or '?':<10} "
        f"{listing.position or '?':<4} {listing.frame_count:>6} {listing.duration_s:>6.1f}  "
        f"{outcome}"
    )


def _show(arguments: argparse.Namespace) -> int:
    with open_recording(arguments.file) as recording:
        metadata, info = recording.metadata, recording.metadata.info
        camera = info.camera
        outcome = metadata.outcome
        lines = [
            f"file: {recording.path}",
            f"operator: {info.operator}",
            f"start time (UTC): {info.start_time_utc}",
            f"format version: {info.format_version}, written by avil {info.software_version}",
            f"frames: {len(recording)} ({recording.duration_s:.2f} s at {info.camera_hz:g} Hz), "
            f"control at {info.control_hz:g} Hz",
            f"camera: {camera.width_px}x{camera.height_px} px, fx {camera.fx_px:.2f} "
            f"fy {camera.fy_px:.2f} cx {camera.cx_px:.2f} cy {camera.cy_px:.2f} px",
            f"end: {metadata.end_status or 'no outcome record'}"
            + (", recovered from a partial file" if metadata.recovered else ""),
            "outcome: "
            + (
                "none"
                if outcome is None
                else f"score {outcome.score:g}, override {outcome.score_override}"
            ),
            "ground truth: "
            + (", ".join(recording.ground_truth_topics) or "none (a camera and joints only)"),
            "topics:",
            *(f"  {topic}: {count}" for topic, count in sorted(recording.message_counts().items())),
            "scene config:",
            json.dumps(recording.scene_config, indent=2),
        ]
    print("\n".join(lines))
    return 0


def _verify(arguments: argparse.Namespace) -> int:
    if not arguments.file.is_file():
        raise FileNotFoundError(f"{arguments.file}: no such file")
    report = verify_recording(arguments.file)
    if report.ok:
        print(f"{report.path}: ok ({report.frame_count} frames)")
        return 0
    for problem in report.problems:
        print(f"{report.path}: {problem}")
    return 1


def _recover(arguments: argparse.Namespace) -> int:
    if not arguments.folder.is_dir():
        raise NotADirectoryError(f"{arguments.folder}: not a folder")
    results = recover_folder(arguments.folder)
    for result in results:
        if result.problem is None:
            frames = result.frames_recovered
            print(f"{result.partial_path.name} -> {result.recording_path}: {frames} frames")
        else:
            print(f"not recovered: {result.problem}")
    print(f"{len(results)} partial file(s) in {arguments.folder}")
    return 0 if all(result.problem is None for result in results) else 1


def _delete(arguments: argparse.Namespace) -> int:
    path = arguments.file
    if not arguments.yes:
        try:
            answer = input(f"delete {path}? [y/N] ")
        except EOFError:
            answer = ""
        if answer.strip().lower() not in ("y", "yes"):
            print("not deleted")
            return 1
    delete_recording(path)
    print(f"deleted {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
