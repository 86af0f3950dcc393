"""`avil-label recordings/`: serve the labeler for a recordings folder, or export or import
its labels without the page.

    avil-label recordings/                      # http://127.0.0.1:8765/
    avil-label recordings/ --port 9000
    avil-label recordings/ --host 0.0.0.0 --allow-remote --token "$(openssl rand -hex 16)"
    avil-label recordings/ --host 0.0.0.0 --allow-remote --token … --public-host lab.example
    avil-label recordings/ --export voc --verified-only   # into recordings/exports/voc-<time>
    avil-label recordings/ --import-voc labelimg_folder/

Binding anything but loopback takes both `--allow-remote` and a token of at least 16
characters (letters, digits, `. _ ~ -`); the page is then opened as
`http://<host>:<port>/?token=<token>`. Bound to every interface (`0.0.0.0`, `::`), the server
answers requests naming any address of the machine; `--public-host NAME` (repeatable) adds
a name it is reached by, such as its DNS name.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import uvicorn

from labeler.app import create_app
from labeler.config import (
    MIN_TOKEN_CHARS,
    LabelerConfig,
    host_name_problem,
    is_loopback,
    token_problem,
)
from labeler.export import ExportFormat, export_labels
from labeler.frame_source import FrameSource
from labeler.sqlite_store import SqliteLabelStore
from labeler.voc import VocError
from labeler.voc_import import import_voc, read_voc_folder


class UsageError(ValueError):
    """Bad command-line input: a one-line message, exit code 2."""


@dataclass(frozen=True)
class LabelArgs:
    recordings_folder: Path
    host: str
    port: int
    allow_remote: bool
    token: str | None
    public_host: list[str] | None  # more names the server is reached by
    no_preannotate: bool
    export: ExportFormat | None  # export and exit instead of serving
    verified_only: bool
    import_voc: Path | None  # import this LabelImg folder and exit instead of serving


def labeler_config(args: LabelArgs) -> LabelerConfig:
    """The server config of the command line, refusing an unsafe one."""
    if not _is_folder(args.recordings_folder):
        raise UsageError(f"{args.recordings_folder}: not a folder")
    if not is_loopback(args.host) and not args.allow_remote:
        raise UsageError(f"--host {args.host}: binding off loopback needs --allow-remote")
    if not is_loopback(args.host) and (args.token is None or len(args.token) < MIN_TOKEN_CHARS):
        raise UsageError(f"--host {args.host}: needs --token of at least {MIN_TOKEN_CHARS} chars")
    if args.token is not None and (problem := token_problem(args.token)) is not None:
        raise UsageError(f"--token: {problem}")
    public_hosts = tuple(args.public_host or ())
    for name in public_hosts:
        if (problem := host_name_problem(name)) is not None:
            raise UsageError(f"--public-host: {problem}")
    return LabelerConfig(
        args.recordings_folder,
        args.host,
        args.port,
        args.token,
        preannotate_on_open=not args.no_preannotate,
        public_hosts=public_hosts,
    )


def _is_folder(path: Path) -> bool:
    try:
        return path.is_dir()
    except OSError:  # a name too long for the file system
        return False


def serve(config: LabelerConfig) -> None:
    """Run the server until interrupted."""
    print(f"avil labeler: {config.page_url}", flush=True)
    uvicorn.run(create_app(config), host=config.host, port=config.port, log_level="warning")


def run_export(config: LabelerConfig, export_format: ExportFormat, verified_only: bool) -> None:
    with SqliteLabelStore(config.database) as store:
        frames = FrameSource()
        try:
            result = export_labels(
                config.recordings_folder,
                store,
                frames,
                export_format,
                config.exports,
                verified_only=verified_only,
                progress=True,
            )
        finally:
            frames.close()
    print(f"{result.frame_count} frames, {result.box_count} boxes -> {result.folder}")


def run_import(config: LabelerConfig, voc_folder: Path) -> None:
    """Import a LabelImg folder, all or nothing: each problem is printed, then a UsageError."""
    if not _is_folder(voc_folder):
        raise UsageError(f"{voc_folder}: not a folder")
    try:
        documents = read_voc_folder(voc_folder)
    except VocError as error:
        raise UsageError(f"nothing imported: {error}") from None
    with SqliteLabelStore(config.database) as store:
        frames = FrameSource()
        try:
            report = import_voc(config.recordings_folder, store, frames, documents)
        finally:
            frames.close()
    for problem in report.problems:
        print(problem, file=sys.stderr)
    if report.problems:
        raise UsageError(f"{voc_folder}: nothing imported ({len(report.problems)} problems)")
    print(f"imported {report.imported_frames} frames from {voc_folder}")


def parse_args(argv: list[str] | None = None) -> LabelArgs:
    parser = argparse.ArgumentParser(
        prog="avil-label", description="Label bowl boxes in recorded frames (a web page)."
    )
    parser.add_argument("recordings_folder", type=Path, help="folder of *.mcap recordings")
    parser.add_argument(
        "--host", default="127.0.0.1", help="address to bind (default: %(default)s, loopback)"
    )
    parser.add_argument(
        "--port", type=int, default=8765, help="port to serve the page on (default: %(default)s)"
    )
    parser.add_argument("--allow-remote", action="store_true", help="allow a non-loopback host")
    parser.add_argument("--token", help="token every request must carry (needed off loopback)")
    parser.add_argument(
        "--public-host",
        action="append",
        metavar="NAME",
        help="a name or address the server is reached by, allowed in Host (repeatable)",
    )
    parser.add_argument(
        "--no-preannotate",
        action="store_true",
        help="open never-labeled recordings empty instead of with their ground-truth boxes",
    )
    action = parser.add_mutually_exclusive_group()
    action.add_argument(
        "--export",
        type=ExportFormat,
        choices=list(ExportFormat),
        help="write the labels in this format into RECORDINGS_FOLDER/exports/ and exit, "
        "instead of serving the page (voc and yolo: LabelImg's formats)",
    )
    action.add_argument("--import-voc", type=Path, help="a folder of LabelImg VOC XML files")
    parser.add_argument("--verified-only", action="store_true", help="export verified frames")
    namespace = parser.parse_args(argv)
    return LabelArgs(**vars(namespace))


def main(argv: list[str] | None = None) -> None:
    try:
        args = parse_args(argv)
        config = labeler_config(args)
        if args.export is not None:
            run_export(config, args.export, args.verified_only)
        elif args.import_voc is not None:
            run_import(config, args.import_voc)
        else:
            serve(config)
    except UsageError as error:
        print(f"avil-label: {error}", file=sys.stderr)
        raise SystemExit(2) from None
