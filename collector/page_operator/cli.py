"""Record demonstrations through the teleop page with the Playwright operator.

    python -m collector.page_operator recordings/page --episodes 3 --positions P1 P2 P3

It starts its own `TeleopServer` on a free loopback port and a headless Chromium, and records
`--episodes` demonstrations into FOLDER, cycling through the positions, each with its own
seed (`--first-seed`, then the next ones), as a person at the page would.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from playwright.sync_api import Error as PlaywrightError

from collector.expert.scripted_expert import ScoopRanges
from collector.page_operator.chromium import chromium_context
from collector.page_operator.operator import Conditions, OperatorConfig, PageDemo, PageOperator
from collector.sim.scene_config import SceneConfig
from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import SessionConfig

VIEWPORT = {"width": 480, "height": 320}  # small: the 3D view is drawn on the CPU


@dataclass(frozen=True)
class PageRecordingConfig:
    """What to record through the page."""

    folder: Path
    episodes: int = 3
    bowl: str = "TG"
    food: str = "granular"
    positions: tuple[str, ...] = ("P1", "P2", "P3")
    first_seed: int = 0
    food_pieces: int | None = None  # None: the food's own count
    operator: str = "page-operator"  # the name written into every recording
    # The server's slow motion: headless Chromium draws the page on the CPU and answers a
    # key press slowly, so at full speed the arm would wait between presses for most of a
    # demo; at 0.25 the presses come about as fast, in simulated time, as a person's on a
    # page that keeps up (decision 029).
    sim_speed: float = 0.25
    vary_scoop: bool = False  # each demo's scoop drawn from its seed, as the expert's are

    def conditions(self, episode: int) -> Conditions:
        position = self.positions[episode % len(self.positions)]
        return Conditions(self.bowl, self.food, position, self.first_seed + episode)


@contextmanager
def page_session(config: PageRecordingConfig) -> Iterator[PageOperator]:
    """A started teleop server on a free loopback port, a headless Chromium on its page,
    and the operator at that page."""
    scene = SceneConfig(bowl=config.bowl, food=config.food, food_pieces=config.food_pieces)
    server = TeleopServer(
        TeleopServerConfig(
            session=SessionConfig(folder=config.folder, operator=config.operator),
            scene=scene,
            port=0,
            sim_speed=config.sim_speed,
        )
    )
    server.start()
    try:
        with (
            tempfile.TemporaryDirectory() as profile,
            chromium_context(Path(profile), VIEWPORT) as context,
        ):
            operator = PageOperator(
                context.new_page(),
                server.url,
                config.folder,
                scene,
                OperatorConfig(scoop_ranges=ScoopRanges() if config.vary_scoop else None),
            )
            operator.open()
            yield operator
    finally:
        server.close()


def record_page_demos(
    config: PageRecordingConfig, on_demo: Callable[[PageDemo], None] | None = None
) -> list[PageDemo]:
    """Record `config.episodes` demonstrations through the page."""
    demos = []
    with page_session(config) as operator:
        for episode in range(config.episodes):
            demo = operator.record(config.conditions(episode))
            demos.append(demo)
            if on_demo is not None:
                on_demo(demo)
    return demos


def describe(demo: PageDemo) -> str:
    refused = f", refused jog after {', '.join(demo.refused)}" if demo.refused else ""
    return (
        f"{demo.path.name}: {demo.conditions.position} seed {demo.conditions.seed}, "
        f"score {demo.auto_score:g}, {demo.actions} key sequences + "
        f"{demo.episode_presses} episode keys, {demo.frames_at_stop} frames at stop, "
        f"{demo.wall_s:.0f} s{refused}"
    )


def parse_args(argv: list[str] | None) -> PageRecordingConfig:
    defaults = PageRecordingConfig(Path())
    parser = argparse.ArgumentParser(
        prog="python -m collector.page_operator",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("folder", type=Path, help="where the recordings go")
    parser.add_argument(
        "--episodes", type=int, default=defaults.episodes, help="demonstrations to record"
    )
    parser.add_argument("--bowl", default=defaults.bowl, help="bowl picked on the page")
    parser.add_argument("--food", default=defaults.food, help="food picked on the page")
    parser.add_argument(
        "--positions",
        nargs="+",
        default=list(defaults.positions),
        help="bowl positions picked on the page, one episode each in turn",
    )
    parser.add_argument(
        "--first-seed",
        type=int,
        default=defaults.first_seed,
        help="seed of the first episode; each next episode takes the next seed",
    )
    parser.add_argument(
        "--food-pieces",
        type=int,
        default=defaults.food_pieces,
        help="the server's food piece count; None: the food's own",
    )
    parser.add_argument(
        "--operator", default=defaults.operator, help="name written into every recording"
    )
    parser.add_argument(
        "--sim-speed",
        type=float,
        default=defaults.sim_speed,
        help="the server's simulated seconds per wall second, in (0, 1]",
    )
    parser.add_argument(
        "--vary-scoop",
        action="store_true",
        help="draw each demo's scoop (entry and lift pitch, heights, drag line) from "
        "its seed, as the scripted expert draws its own; off: the default scoop every time",
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    return PageRecordingConfig(
        folder=args.folder,
        episodes=args.episodes,
        bowl=args.bowl,
        food=args.food,
        positions=tuple(args.positions),
        first_seed=args.first_seed,
        food_pieces=args.food_pieces,
        operator=args.operator,
        sim_speed=args.sim_speed,
        vary_scoop=args.vary_scoop,
    )


def main(argv: list[str] | None = None) -> int:
    config = parse_args(argv)
    try:
        record_page_demos(config, on_demo=lambda demo: print(describe(demo), flush=True))
    except (RuntimeError, ValueError, PlaywrightError) as error:
        print(f"error: {str(error).splitlines()[0]}", file=sys.stderr)
        return 1
    return 0
