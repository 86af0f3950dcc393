"""Recording read speed: random-access frame latency and streaming decode throughput.

    .venv/bin/python bench/bench_recording_read.py [--seconds 60] [--reads 300]

Writes a `--seconds` long 30 Hz 320x240 recording into a temporary folder, then measures
opening it (summary and message indexes only), `frame_rgb(i)` at random indices (JPEG
decoding included, a new reader-side chunk every time) and `iter_frames()` with every
image decoded.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from recording_bench_episode import CAMERA_HZ, write_episode

from collector.recording.reader import open_recording


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated episode length")
    parser.add_argument("--reads", type=int, default=300, help="random frame reads to time")
    arguments = parser.parse_args()
    frame_count = round(arguments.seconds * CAMERA_HZ)
    with tempfile.TemporaryDirectory() as folder:
        write_episode(Path(folder), "read", 320, 240, frame_count)
        path = Path(folder) / "read.mcap"
        print(f"recording: {frame_count} frames at 320x240, {path.stat().st_size / 2**20:.1f} MiB")

        start_s = time.perf_counter()
        recording = open_recording(path)
        print(f"open (summary + message indexes): {(time.perf_counter() - start_s) * 1e3:.1f} ms")

        indices = np.random.default_rng(0).integers(0, frame_count, arguments.reads)
        latencies_ms = []
        for index in indices:
            start_s = time.perf_counter()
            recording.frame_rgb(int(index))
            latencies_ms.append((time.perf_counter() - start_s) * 1e3)
        p50_ms, p95_ms = np.percentile(latencies_ms, [50, 95])

        start_s = time.perf_counter()
        decoded = sum(1 for frame in recording.iter_frames() if frame.rgb() is not None)
        stream_fps = decoded / (time.perf_counter() - start_s)
        recording.close()
    print(
        f"read: random-access frame_rgb p50 {p50_ms:.2f} ms, p95 {p95_ms:.2f} ms "
        f"({arguments.reads} reads); streaming read + decode {stream_fps:.0f} frames/s"
    )


if __name__ == "__main__":
    main()
