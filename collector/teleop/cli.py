"""`avil-collect`: teach the simulated UR5e to scoop in the browser and record demos.

    avil-collect                                  # http://127.0.0.1:8080/
    avil-collect recordings/ --port 9000
    avil-collect --conditions lab.toml --bowl soup_bowl --position near_left
    avil-collect --host 0.0.0.0 --allow-remote --public-host robot-pc.lan \
        --token "$(openssl rand -hex 16)"        # http://robot-pc.lan:8080/?token=...

Starts the teleop page on the default scene (or the one the options name), prints its URL
and serves until Ctrl-C. `--conditions` adds a lab's own bowls, foods, positions and
distractor sets (`collector.sim.condition_file`) to the paper's: the options and the page's
dropdowns then name those too. The page answers only requests that name it in `Host` and,
from a browser, come from its own origin (`collector.teleop.access`). It binds loopback
unless `--allow-remote` is given, which also needs a `--token` every request must carry; a
remote browser reaches it by the bound address, this machine's name or a `--public-host`.
Exit code 2 on bad input (a bad conditions file, a name it lacks) or a taken port (one line
on stderr, no traceback).
"""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Sequence
from pathlib import Path

from collector.recording import contract
from collector.recording.types import RecordingError
from collector.sim.condition_file import add_conditions_argument, conditions_from_file
from collector.sim.scene_config import SceneConfig
from collector.teleop.access import MIN_TOKEN_CHARS, is_loopback
from collector.teleop.server import LOOPBACK_HOST, TeleopServer, TeleopServerConfig
from collector.teleop.session import SessionConfig
from collector.teleop.view import FULL_DETAIL, ViewDetail

PROGRAM = "avil-collect"


def main(argv: Sequence[str] | None = None) -> int:
    try:
        config = parse_config(argv)
        server = TeleopServer(config)
    except (RecordingError, OSError, ValueError) as error:
        print(f"{PROGRAM}: error: {error}", file=sys.stderr)
        return 2
    if not is_loopback(config.host):
        print(
            f"{PROGRAM}: WARNING: serving on {config.host}: anyone who can reach this port "
            "and has the token can drive the robot and write recordings; plain HTTP carries "
            "the token unencrypted.",
            file=sys.stderr,
        )
    for result in server.recovered:
        print(f"recovered {result.partial_path.name}: {result.problem or 'ok'}")
    print(f"avil-collect: recording into {config.session.folder}/")
    print(f"Open {server.url} in a browser (Ctrl-C to quit).", flush=True)
    server.start()
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        unsaved = server.session.recording_path
        print("stopping" if unsaved is None else f"stopping; discarding {unsaved.name}")
    finally:
        server.close()
    return 0


def parse_config(argv: Sequence[str] | None = None) -> TeleopServerConfig:
    """The server config of `avil-collect ARGV` (see `config_from_arguments`)."""
    return config_from_arguments(_parser().parse_args(argv))


def config_from_arguments(arguments: argparse.Namespace) -> TeleopServerConfig:
    """The server config the options describe; a remote host without the flag and a token,
    a bad conditions file and a condition name outside it are errors."""
    if not is_loopback(arguments.host):
        if not arguments.allow_remote:
            raise ValueError(
                f"--host {arguments.host}: serving beyond this machine needs --allow-remote"
            )
        if arguments.token is None:
            raise ValueError(
                f"--host {arguments.host}: serving beyond this machine needs --token "
                f"(at least {MIN_TOKEN_CHARS} characters)"
            )
    if not 0 < arguments.port < 65536:
        raise ValueError(f"--port {arguments.port}: not a TCP port")
    for option, seconds in (
        ("--lead-in-s", arguments.lead_in_s),
        ("--tail-kept-s", arguments.tail_kept_s),
    ):
        if not seconds >= 0:  # NaN too
            raise ValueError(f"{option} {seconds:g}: must be a number of seconds >= 0")
    scene = SceneConfig(
        bowl=arguments.bowl,
        food=arguments.food,
        position=arguments.position,
        distractors=arguments.distractors,
        distractor_set=arguments.distractor_set,
        seed=arguments.seed,
        conditions=conditions_from_file(arguments.conditions),
    )
    return TeleopServerConfig(
        session=SessionConfig(
            folder=arguments.folder,
            operator=arguments.operator,
            lead_in_s=arguments.lead_in_s,
            tail_kept_s=arguments.tail_kept_s,
        ),
        scene=scene,
        host=arguments.host,
        port=arguments.port,
        public_hosts=tuple(arguments.public_host),
        token=arguments.token,
        sim_speed=arguments.sim_speed,
        view_detail=FULL_DETAIL if arguments.full_detail else ViewDetail(),
    )


def _parser() -> argparse.ArgumentParser:
    defaults = SceneConfig()
    parser = argparse.ArgumentParser(prog=PROGRAM, description=__doc__.splitlines()[0])
    parser.add_argument(
        "folder",
        nargs="?",
        type=Path,
        default=contract.DEFAULT_RECORDINGS_DIR,
        help="recordings folder the episodes are written to (default: %(default)s)",
    )
    parser.add_argument(
        "--port", type=int, default=8080, help="port to serve the page on (default: %(default)s)"
    )
    parser.add_argument(
        "--host", default=LOOPBACK_HOST, help="address to bind (default: %(default)s)"
    )
    parser.add_argument(
        "--allow-remote",
        action="store_true",
        help="allow a --host off loopback (needs --token)",
    )
    parser.add_argument(
        "--token",
        help=f"token every request must carry, at least {MIN_TOKEN_CHARS} characters "
        "(needed off loopback; the printed URL carries it)",
    )
    parser.add_argument(
        "--public-host",
        action="append",
        default=[],
        metavar="NAME",
        help="a name remote browsers use for this machine (repeatable)",
    )
    parser.add_argument(
        "--operator",
        default="operator",
        help="your name, written into each recording (default: %(default)s)",
    )
    parser.add_argument(
        "--lead-in-s",
        type=float,
        default=SessionConfig.lead_in_s,
        help="seconds of the still arm kept before the spoon first moves: an episode's first "
        "frame (default: %(default)s)",
    )
    parser.add_argument(
        "--tail-kept-s",
        type=float,
        default=SessionConfig.tail_kept_s,
        help="seconds of the idle tail after the arm's last motion that the review's default "
        "trim keeps (default: %(default)s)",
    )
    parser.add_argument(
        "--sim-speed",
        type=float,
        default=TeleopServerConfig.sim_speed,
        help="simulated seconds per wall second, in (0, 1]: below 1 the simulation runs in "
        "slow motion, for careful teaching or a slow browser; recordings stay 30 Hz in "
        "simulated time (default: %(default)s)",
    )
    parser.add_argument(
        "--full-detail",
        action="store_true",
        help="draw the arm's meshes as loaded, rounder food and image-based lighting; by "
        "default the page draws lighter meshes, which a browser without a GPU redraws "
        "several times faster (default: off)",
    )
    add_conditions_argument(parser)
    for option, default in (
        ("bowl", defaults.bowl),
        ("food", defaults.food),
        ("position", defaults.position),
    ):
        parser.add_argument(
            f"--{option}",
            default=default,
            help=f"the first scene's {option}: a name of the paper's or the --conditions "
            "file's (default: %(default)s)",
        )
    parser.add_argument("--distractors", action="store_true", help="objects beside the bowl")
    parser.add_argument(
        "--distractor-set",
        default=defaults.distractor_set,
        help="the props --distractors places (default: %(default)s)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=defaults.seed,
        help="the first scene's seed: bowl jitter and food packing (default: %(default)s)",
    )
    return parser


if __name__ == "__main__":
    sys.exit(main())
