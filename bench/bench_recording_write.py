"""Recording write speed: frames per second through EpisodeWriter, JPEG encoding included.

    .venv/bin/python bench/bench_recording_write.py [--seconds 20]

Writes `--seconds` of 30 Hz frames at 320x240 and at 640x480 into a temporary folder.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from recording_bench_episode import CAMERA_HZ, write_episode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated episode length")
    arguments = parser.parse_args()
    frame_count = round(arguments.seconds * CAMERA_HZ)
    results = []
    with tempfile.TemporaryDirectory() as folder:
        for width_px, height_px in ((320, 240), (640, 480)):
            name = f"write_{width_px}x{height_px}"
            elapsed_s = write_episode(Path(folder), name, width_px, height_px, frame_count)
            size_mib = (Path(folder) / f"{name}.mcap").stat().st_size / 2**20
            print(
                f"{width_px}x{height_px}: {frame_count} frames, {size_mib:.1f} MiB "
                f"({size_mib * 1024 / frame_count:.1f} KiB/frame) in {elapsed_s:.2f} s"
            )
            results.append(f"{width_px}x{height_px} {frame_count / elapsed_s:.0f} frames/s")
    print("write speed: " + ", ".join(results))


if __name__ == "__main__":
    main()
