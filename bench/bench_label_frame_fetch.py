"""Labeler frame fetch latency over HTTP, from a 5-minute 30 Hz 320x240 recording.

    .venv/bin/python bench/bench_label_frame_fetch.py [--seconds 300] [--fetches 400]

Writes the recording into a temporary folder, starts `avil-label` on a loopback port as its
own process, and times `GET /api/recordings/<name>/frames/<i>.jpg` over one keep-alive
connection: stepping to the next frame (the `d` key) and jumping to random frames (the
scrubber). The first fetch (opening the file and its index) is timed apart.
"""

from __future__ import annotations

import argparse
import http.client
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from recording_bench_episode import CAMERA_HZ, write_episode

HOST = "127.0.0.1"
PORT = 8799


def fetch_ms(connection: http.client.HTTPConnection, index: int) -> float:
    start_s = time.perf_counter()
    connection.request("GET", f"/api/recordings/long.mcap/frames/{index}.jpg")
    response = connection.getresponse()
    body = response.read()
    elapsed_ms = (time.perf_counter() - start_s) * 1000
    if response.status != 200 or body[:2] != b"\xff\xd8":
        raise RuntimeError(f"frame {index}: HTTP {response.status}")
    return elapsed_ms


def wait_until_serving() -> None:
    for _attempt in range(200):
        try:
            connection = http.client.HTTPConnection(HOST, PORT, timeout=1)
            connection.request("GET", "/api/classes")
            connection.getresponse().read()
            return
        except OSError:
            time.sleep(0.05)
    raise RuntimeError("avil-label did not start")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=300.0, help="recording length")
    parser.add_argument("--fetches", type=int, default=400, help="fetches per access pattern")
    arguments = parser.parse_args()
    frame_count = round(arguments.seconds * CAMERA_HZ)
    with tempfile.TemporaryDirectory() as folder:
        write_episode(Path(folder), "long", 320, 240, frame_count)
        size_mib = (Path(folder) / "long.mcap").stat().st_size / 2**20
        print(f"recording: {frame_count} frames, {size_mib:.0f} MiB")
        command = [sys.executable, "-c", "from labeler.cli import main; main()"]
        server = subprocess.Popen([*command, folder, "--port", str(PORT)])
        try:
            wait_until_serving()
            connection = http.client.HTTPConnection(HOST, PORT, timeout=10)
            first_ms = fetch_ms(connection, 0)
            start = frame_count // 3
            sequential = [fetch_ms(connection, start + i) for i in range(arguments.fetches)]
            rng = np.random.default_rng(0)
            jumps = rng.integers(0, frame_count, arguments.fetches)
            random = [fetch_ms(connection, int(index)) for index in jumps]
        finally:
            server.terminate()
            server.wait(timeout=10)
    print(f"first fetch (opens the file): {first_ms:.1f} ms")
    for name, times in (("next frame", sequential), ("random frame", random)):
        p50, p95 = np.percentile(times, [50, 95])
        print(f"{name}: p50 {p50:.2f} ms, p95 {p95:.2f} ms over {len(times)} fetches")
    p50, p95 = np.percentile(random, [50, 95])
    print(
        f"labeler frame fetch over HTTP, {frame_count}-frame 320x240 recording, random frames: "
        f"p50 {p50:.2f} ms, p95 {p95:.2f} ms"
    )


if __name__ == "__main__":
    main()
