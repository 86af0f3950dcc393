"""Action-to-status latency of the teleop page, as a person sees it, in real Chromium.

    .venv/bin/python bench/bench_teleop_status.py [--cycles 5] [--full-detail]

Opens the page in headless Debian chromium (WebGL on the CPU: Mesa's llvmpipe, else
SwiftShader; 1000 × 640 unless `--viewport` says) on the default scene and goes through one
episode per cycle with the keys the page lists: R (start), 9 (jog up: the spoon moves, so
the episode begins; 1 s recorded after it, so the episode can be saved), R (stop), 1 (score
override), then X (discard) in odd cycles and K (save) and N (reset the scene) in even
ones. For each press it times, from just before the key goes down, until the page's status
shows what the action did ("waiting for the spoon to move", "Episode: recording", "Stopped:
automatic score", "override 1", "Discarded.", "Saved", "Scene reset."), polling the page's
text every 10 ms, and until it first shows the action at all (the start and the reset show
"resetting the scene" while the scene resets, the save "saving"; the others show their
result at once). The server sends the status in the tick the action is applied; viser's
page applies incoming messages once per drawn frame, so the page's frame rate, printed too,
bounds it. Prints p50 / p95 per action, over all actions to the result, then to the first
status showing the action last (goal: within 0.5 s).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' page helpers

import collector  # noqa: F401  (picks the offscreen GL backend)
from collector.sim.scene_config import SceneConfig
from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import SessionConfig
from collector.teleop.view import FULL_DETAIL, ViewDetail
from tests.teleop_browser_helpers import chromium_page, open_teleop_page

# (key, what the status shows once the action is applied, what it shows while a slow action
# runs: the start resets the scene first, and the seconds waited after it)
EPISODE = (
    ("r", "waiting for the spoon to move", "starting: resetting the scene", 0.0),
    ("9", "Episode: recording", None, 1.0),
    ("r", "Stopped: automatic score", None, 0.0),
    ("1", "override 1", None, 0.0),
)
CYCLES = (
    (*EPISODE, ("x", "Discarded.", None, 0.0)),
    (
        *EPISODE,
        ("k", "Saved ", "saving", 0.0),
        ("n", "Scene reset.", "resetting the scene", 0.0),
    ),
)
_SHOWN = """texts => [...document.querySelectorAll('p')].some(
    p => texts.some(text => p.textContent.includes(text)))"""
_FRAME_RATE = """seconds => new Promise(resolve => {
    let frames = 0; const start = performance.now();
    const count = now => { frames += 1;
        if (now - start < 1000 * seconds) requestAnimationFrame(count);
        else resolve(frames / ((now - start) / 1000)); };
    requestAnimationFrame(count); })"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--cycles", type=int, default=5, help="episodes gone through (default: %(default)s)"
    )
    parser.add_argument(
        "--food-pieces",
        type=int,
        help="food pieces in the bowl (default: as many as fill it, the default scene's)",
    )
    parser.add_argument(
        "--viewport",
        type=int,
        nargs=2,
        default=(1000, 640),
        metavar=("WIDTH", "HEIGHT"),
        help="the browser window's size in pixels (default: 1000 640)",
    )
    parser.add_argument(
        "--full-detail",
        action="store_true",
        help="draw the page as `avil-collect --full-detail` does (default: the lighter page)",
    )
    arguments = parser.parse_args()
    latencies_s: dict[str, list[float]] = {
        shown: [] for cycle in CYCLES for _key, shown, _pending, _wait_s in cycle
    }
    first_s: list[float] = []  # until the status first shows the action: pending or done
    with tempfile.TemporaryDirectory() as folder:
        config = TeleopServerConfig(
            session=SessionConfig(folder=Path(folder)),
            scene=SceneConfig(food_pieces=arguments.food_pieces),
            port=0,
            view_detail=FULL_DETAIL if arguments.full_detail else ViewDetail(),
        )
        server = TeleopServer(config)
        server.start()
        try:
            viewport = dict(zip(("width", "height"), arguments.viewport, strict=True))
            with chromium_page(viewport) as page:
                open_teleop_page(page, server)
                frames_per_s = page.evaluate(_FRAME_RATE, 3.0)
                for cycle in range(arguments.cycles):
                    for key, shown, pending, wait_s in CYCLES[cycle % len(CYCLES)]:
                        pressed_s = time.perf_counter()
                        page.keyboard.press(key)
                        texts = [shown] if pending is None else [pending, shown]
                        page.wait_for_function(_SHOWN, arg=texts, polling=10, timeout=60_000)
                        first_s.append(time.perf_counter() - pressed_s)
                        page.wait_for_function(_SHOWN, arg=[shown], polling=10, timeout=60_000)
                        latencies_s[shown].append(time.perf_counter() - pressed_s)
                        page.wait_for_timeout(1e3 * wait_s)
                    page.wait_for_timeout(500)
        finally:
            server.close()
    print(f"page frame rate before the cycles: {frames_per_s:.1f} frames/s")
    for shown, values in latencies_s.items():
        if not values:
            continue
        p50, p95 = np.percentile(1e3 * np.array(values), [50, 95])
        print(f"{shown!r}: p50 {p50:.0f} ms, p95 {p95:.0f} ms")
    every = 1e3 * np.concatenate([values for values in latencies_s.values() if values])
    p50, p95 = np.percentile(every, [50, 95])
    print(
        f"action to its result shown on the page ({every.size} actions): "
        f"p50 {p50:.0f} ms, p95 {p95:.0f} ms, max {every.max():.0f} ms"
    )
    first = 1e3 * np.array(first_s)
    p50, p95 = np.percentile(first, [50, 95])
    print(
        f"action to status shown on the page, pending or done ({first.size} actions): "
        f"p50 {p50:.0f} ms, p95 {p95:.0f} ms, max {first.max():.0f} ms"
    )


if __name__ == "__main__":
    main()
