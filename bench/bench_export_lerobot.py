"""LeRobot export rate (frames/s) and the dataset's size against the recordings'.

    .venv/bin/python bench/bench_export_lerobot.py [FOLDER] [--episodes 2]

Exports FOLDER (e.g. the pipeline's `pipeline/seed-0/recordings`, its 30 demos) with
`export_lerobot`, as `avil-recordings export-lerobot` does: every recording verified, every
frame decoded from JPEG and encoded to H.264, the Parquet and metadata written. Without
FOLDER it first records `--episodes` scripted-expert demos (TG, granular, P1-P3, rendered
320x240 frames) into a temporary folder; that recording is not timed. The time counts the
whole export, verification included; the sizes are the `*.mcap` files against every file of
the dataset.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from collector.expert.demos import DemosConfig, make_demos
from collector.lerobot.export import ExportConfig, export_lerobot
from collector.recording import contract

_MIB = 2**20


def folder_bytes(folder: Path, pattern: str) -> int:
    return sum(path.stat().st_size for path in folder.glob(pattern) if path.is_file())


def measure(recordings: Path, scratch: Path) -> None:
    dataset = scratch / "dataset"
    start_s = time.perf_counter()
    result = export_lerobot(ExportConfig(recordings, dataset), progress=False)
    elapsed_s = time.perf_counter() - start_s
    mcap_bytes = folder_bytes(recordings, f"*{contract.RECORDING_SUFFIX}")
    dataset_bytes = folder_bytes(dataset, "**/*")
    video_bytes = folder_bytes(dataset, "videos/**/*.mp4")
    print(
        f"{result.episodes} episodes, {result.frames} frames exported in {elapsed_s:.1f} s; "
        f"recordings {mcap_bytes / _MIB:.1f} MiB, dataset {dataset_bytes / _MIB:.2f} MiB "
        f"(video {video_bytes / _MIB:.2f} MiB)"
    )
    print(
        f"export: {result.frames / elapsed_s:.0f} frames/s; dataset size "
        f"{100 * dataset_bytes / mcap_bytes:.1f} % of the MCAP size"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "folder", nargs="?", type=Path, help="recordings to export (default: make demos)"
    )
    parser.add_argument(
        "--episodes", type=int, default=2, help="demos to make without FOLDER (default: 2)"
    )
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        recordings = arguments.folder
        if recordings is None:
            recordings = Path(scratch) / "recordings"
            make_demos(DemosConfig(folder=recordings, episodes=arguments.episodes), progress=False)
        measure(recordings, Path(scratch))


if __name__ == "__main__":
    main()
