"""Drag-to-arm latency of the teleop page, measured in the server, driven by real Chromium.

    .venv/bin/python bench/bench_teleop_latency.py [--drags 4]

Opens the page in headless Debian chromium (WebGL on the CPU: Mesa's llvmpipe, else
SwiftShader; `collector.page_operator.chromium`) on the default scene and
drags the red move arrow (the table's x axis) back and forth with the mouse. For every
handle update the server takes two spans from the moment the update was received (viser's
callback): until the joint targets it produced were applied to the physics, and until the
arm's new pose was sent to the page (pose updates go out at 30 Hz, so this includes waiting
for the next one). The browser's own frame time (a fraction of a second drawn on the CPU) is
not part of it.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' page helpers

import collector  # noqa: F401  (picks the offscreen GL backend)
from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import SessionConfig
from tests.teleop_browser_helpers import (
    chromium_page,
    drag_move_arrow,
    open_teleop_page,
    wait_for,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--drags", type=int, default=4, help="mouse drags of 6 cm each (default: %(default)s)"
    )
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        config = TeleopServerConfig(session=SessionConfig(folder=Path(folder)), port=0)
        server = TeleopServer(config)
        server.start()
        try:
            with chromium_page({"width": 1000, "height": 640}) as page:
                open_teleop_page(page, server)
                for drag in range(arguments.drags):
                    before = server.latency.drag_count
                    drag_move_arrow(page, server, 0, 0.06 if drag % 2 == 0 else -0.06)
                    wait_for(lambda n=before: server.latency.drag_count > n, "handle updates")
        finally:
            server.close()
    applied = server.latency.percentiles_ms("applied")
    sent = server.latency.percentiles_ms("sent")
    print(f"handle updates received: {server.latency.drag_count}")
    print(f"received -> joint targets applied: p50 {applied[0]:.1f} ms, p95 {applied[1]:.1f} ms")
    print(
        f"drag-to-arm latency (received -> new pose sent): p50 {sent[0]:.1f} ms, "
        f"p95 {sent[1]:.1f} ms"
    )


if __name__ == "__main__":
    main()
