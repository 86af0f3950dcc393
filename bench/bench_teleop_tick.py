"""Teleop server tick time: the simulation thread's work per 60 Hz tick, default scene.

    .venv/bin/python bench/bench_teleop_tick.py [--seconds 8]

Runs the real `TeleopServer` (viser, no browser connected) on the default scene (TG bowl,
granular food, P1): first idle, then recording an episode (camera worker rendering 30 Hz
frames, MCAP writing). The tick time is the loop's work (physics, IK, recorder, pose
updates to the page), without the pacer's sleep; the real-time factor is over the last
second. A tick must stay under 16.7 ms for real time.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import collector  # noqa: F401  (picks the offscreen GL backend)
from collector.teleop.gui import Action
from collector.teleop.latency import LatencyLog
from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import SessionConfig


def measure(server: TeleopServer, seconds: float, label: str) -> list[float]:
    server.latency = LatencyLog()
    time.sleep(seconds)
    p50, p95 = server.latency.percentiles_ms("tick")
    rtf = server.pacer.real_time_factor
    print(f"{label:<10} tick p50 {p50:5.1f} ms  p95 {p95:5.1f} ms  real-time factor {rtf:.2f}")
    return [p50, p95]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0, help="per phase")
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        config = TeleopServerConfig(session=SessionConfig(folder=Path(folder)), port=0)
        server = TeleopServer(config)
        server.start()
        try:
            time.sleep(1.0)  # past the first ticks' warm-up
            measure(server, arguments.seconds, "idle")
            server.request(Action.TOGGLE_RECORDING)
            time.sleep(1.0)
            p50, p95 = measure(server, arguments.seconds, "recording")
        finally:
            server.close()
    print(f"server tick while recording: p50 {p50:.1f} ms, p95 {p95:.1f} ms")


if __name__ == "__main__":
    main()
