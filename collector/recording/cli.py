"""`avil-recordings`: list, show, verify, recover, trim and delete episode recordings.

A thin layer over `catalog`, `reader`, `verify`, `recovery` and `trim`. Exit codes: 0 success, 1 a
verification failed, a file shown is damaged, or something was left undone, 2 bad input (one
line on stderr, no traceback).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from collector.lerobot.cli import add_export_parser
from collector.recording import contract
from collector.recording.catalog import RecordingListing, delete_recording, list_recordings
from collector.recording.frame_ranges import format_ranges
from collector.recording.reader import open_recording
from collector.recording.recovery import RecoveryResult, recover_damaged, recover_folder
from collector.recording.trim import trim_recording
from collector.recording.types import RecordingError
from collector.recording.verify import verify_recording

PROGRAM = "avil-recordings"


def main(argv: Sequence[str] | None = None) -> int:
    arguments = _parser().parse_args(argv)
    try:
        return arguments.command(arguments)
    except (RecordingError, OSError, ValueError) as error:
        print(_printable(f"{PROGRAM}: error: {error}"), file=sys.stderr)
        return 2


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROGRAM, description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(required=True, metavar="COMMAND")
    default_folder = contract.DEFAULT_RECORDINGS_DIR

    listing = commands.add_parser("list", help="recordings in a folder, one line each")
    listing.add_argument(
        "folder", nargs="?", type=Path, default=default_folder, help="(default: %(default)s)"
    )
    listing.set_defaults(command=_list)

    show = commands.add_parser("show", help="everything one recording says about itself")
    show.add_argument("file", type=Path, help="the recording (*.mcap)")
    show.set_defaults(command=_show)

    verify = commands.add_parser("verify", help="check a recording against the contract")
    verify.add_argument("file", type=Path, help="the recording (*.mcap)")
    verify.set_defaults(command=_verify)

    recover = commands.add_parser(
        "recover", help="turn the partial files of a folder, or one damaged file, into recordings"
    )
    recover.add_argument(
        "path",
        nargs="?",
        type=Path,
        default=default_folder,
        help="a folder (its *.partial.mcap files) or one file (default: %(default)s)",
    )
    recover.set_defaults(command=_recover)

    trim_help = "keep frames A to B of a recording; the trimmed copy replaces it atomically"
    trim = commands.add_parser("trim", help=trim_help, description=trim_help)
    trim.add_argument("file", type=Path, help="the recording (*.mcap) to trim")
    trim.add_argument(
        "--start-frame",
        type=int,
        required=True,
        metavar="A",
        help="the first frame kept, counted from 0 as `show` counts the frames",
    )
    trim.add_argument(
        "--end-frame",
        type=int,
        required=True,
        metavar="B",
        help=f"the last frame kept (included); at least {contract.MIN_EPISODE_FRAMES} frames "
        "are kept",
    )
    trim.add_argument(
        "--output",
        type=Path,
        help="write the trimmed recording here instead, leaving FILE as it is (default: FILE)",
    )
    trim.set_defaults(command=_trim)

    delete = commands.add_parser("delete", help="delete one recording")
    delete.add_argument("file", type=Path, help="the recording (*.mcap)")
    delete.add_argument("--yes", action="store_true", help="do not ask for confirmation")
    delete.set_defaults(command=_delete)

    add_export_parser(commands)
    return parser


def _list(arguments: argparse.Namespace) -> int:
    listings = list_recordings(arguments.folder)
    print(f"{'file':<32} {'bowl':<4} {'food':<10} {'pos':<4} {'frames':>6} {'dur s':>6}  outcome")
    for listing in listings:
        print(_printable(_listing_line(listing)))
    print(_printable(f"{len(listings)} file(s) in {arguments.folder}"))
    return 0


def _listing_line(listing: RecordingListing) -> str:
    name = listing.path.name
    if listing.problem is not None:
        return f"{name:<32} {listing.problem}"
    return (
        f"{name:<32} {listing.bowl or '?':<4} {listing.food or '?':<10} "
        f"{listing.position or '?':<4} {listing.frame_count:>6} {listing.duration_s:>6.1f}  "
        f"{_outcome_text(listing)}"
    )


def _outcome_text(listing: RecordingListing) -> str:
    """The score or how the episode ended, after what its recovery lost if it was recovered."""
    parts = [] if listing.recovery_note is None else [listing.recovery_note]
    if listing.outcome is not None:
        score = f"score {listing.outcome.effective_score:g}"
        if listing.outcome.score_override is not None:
            score += f" (override of {listing.outcome.score:g})"
        parts.append(score)
    elif listing.end_status == contract.END_STATUS_INTERRUPTED:
        parts.append("interrupted")
    elif listing.end_status is not None:  # None: recovered from a partial file, never closed
        parts.append("unscored")
    return "; ".join(parts)


def _printable(text: str) -> str:
    """`text` as the terminal can show it: the bytes of file names that are not UTF-8
    escaped."""
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


def _show(arguments: argparse.Namespace) -> int:
    with open_recording(arguments.file) as recording:
        chunks = recording.check_chunks()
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
            f"end: {metadata.end_status or 'no outcome record'}",
            *(
                []
                if metadata.recovery is None
                else [
                    f"recovery: {metadata.recovery.describe()}, from "
                    f"{metadata.recovery.source_file} at {metadata.recovery.recovered_at_utc}"
                ]
            ),
            "outcome: "
            + (
                "none"
                if outcome is None
                else f"score {outcome.score:g}, override {outcome.score_override}"
            ),
            "ground truth: "
            + (", ".join(recording.ground_truth_topics) or "none (a camera and joints only)"),
            f"chunks: {chunks.describe()}",
            "topics:",
            *(f"  {topic}: {count}" for topic, count in sorted(recording.message_counts().items())),
            "scene config:",
            json.dumps(recording.scene_config, indent=2),
        ]
    print(_printable("\n".join(lines)))
    if not chunks.ok:
        print(
            _printable(f"{arguments.file}: {chunks.describe()} (run `{PROGRAM} recover FILE`)"),
            file=sys.stderr,
        )
        return 1
    return 0


def _verify(arguments: argparse.Namespace) -> int:
    if not arguments.file.is_file():
        raise FileNotFoundError(f"{arguments.file}: no such file")
    report = verify_recording(arguments.file)
    if report.ok:
        print(_printable(f"{report.path}: ok ({report.frame_count} frames)"))
        return 0
    for problem in report.problems:
        print(_printable(f"{report.path}: {problem}"))
    return 1


def _recover(arguments: argparse.Namespace) -> int:
    path = arguments.path
    if path.is_dir():
        results = recover_folder(path)
    elif path.is_file():
        results = [recover_damaged(path)]
    else:
        raise FileNotFoundError(f"{path}: no such folder or file")
    for result in results:
        print(_printable(_recovery_line(result)))
    if path.is_dir():
        print(_printable(f"{len(results)} partial file(s) in {path}"))
    return 0 if all(result.problem is None for result in results) else 1


def _recovery_line(result: RecoveryResult) -> str:
    if result.problem is not None:
        return f"not recovered: {result.problem}"
    lost = sum(len(frame_range) for frame_range in result.lost_frame_ranges)
    line = (
        f"{result.partial_path.name} -> {result.recording_path}: {result.frames_recovered} frames"
    )
    if lost:
        line += f", {lost} lost ({format_ranges(result.lost_frame_ranges)})"
    if result.kept_as is not None:
        line += f"; the damaged file is kept as {result.kept_as.name}"
    return line


def _trim(arguments: argparse.Namespace) -> int:
    result = trim_recording(
        arguments.file, arguments.start_frame, arguments.end_frame, output=arguments.output
    )
    print(
        _printable(
            f"{result.path}: frames {result.first_frame} to {result.last_frame} of "
            f"{arguments.file.name} kept ({result.frames_kept} frames)"
        )
    )
    return 0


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
    print(_printable(f"deleted {path}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
