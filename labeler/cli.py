"""`avil-label recordings/`: serve the labeler for a recordings folder.

    avil-label recordings/                      # http://127.0.0.1:8765/
    avil-label recordings/ --port 9000
    avil-label recordings/ --host 0.0.0.0 --allow-remote --token "$(openssl rand -hex 16)"

Binding anything but loopback takes both `--allow-remote` and a token of at least 16
characters; the page is then opened as `http://<host>:<port>/?token=<token>`.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import uvicorn

from labeler.app import create_app
from labeler.config import MIN_TOKEN_CHARS, LabelerConfig, is_loopback


class UsageError(ValueError):
    """Bad command-line input: a one-line message, exit code 2."""


@dataclass(frozen=True)
class ServeArgs:
    recordings_folder: Path
    host: str
    port: int
    allow_remote: bool
    token: str | None
    no_preannotate: bool


def labeler_config(args: ServeArgs) -> LabelerConfig:
    """The server config of the command line, refusing an unsafe one."""
    if not args.recordings_folder.is_dir():
        raise UsageError(f"{args.recordings_folder}: not a folder")
    if not is_loopback(args.host) and not args.allow_remote:
        raise UsageError(f"--host {args.host}: binding off loopback needs --allow-remote")
    if not is_loopback(args.host) and (args.token is None or len(args.token) < MIN_TOKEN_CHARS):
        raise UsageError(f"--host {args.host}: needs --token of at least {MIN_TOKEN_CHARS} chars")
    return LabelerConfig(
        args.recordings_folder,
        args.host,
        args.port,
        args.token,
        preannotate_on_open=not args.no_preannotate,
    )


def serve(config: LabelerConfig) -> None:
    """Run the server until interrupted."""
    query = "" if config.token is None else f"?token={config.token}"
    print(f"avil labeler: http://{config.host}:{config.port}/{query}", flush=True)
    uvicorn.run(create_app(config), host=config.host, port=config.port, log_level="warning")


def parse_args(argv: list[str] | None = None) -> ServeArgs:
    parser = argparse.ArgumentParser(prog="avil-label", description=__doc__.splitlines()[0])
    parser.add_argument("recordings_folder", type=Path, help="folder of *.mcap recordings")
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (loopback)")
    parser.add_argument("--port", type=int, default=8765)
    parser.add_argument("--allow-remote", action="store_true", help="allow a non-loopback host")
    parser.add_argument("--token", help="token every request must carry (needed off loopback)")
    parser.add_argument(
        "--no-preannotate",
        action="store_true",
        help="open never-labeled recordings empty instead of with their ground-truth boxes",
    )
    namespace = parser.parse_args(argv)
    return ServeArgs(**vars(namespace))


def main(argv: list[str] | None = None) -> None:
    try:
        config = labeler_config(parse_args(argv))
    except UsageError as error:
        print(f"avil-label: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    serve(config)
