"""Scripted-expert episodes per minute, recorded, in the default scene (TG, granular, P1).

    .venv/bin/python bench/bench_expert_episodes.py [--episodes 4]

Each episode is what `avil-demos` makes: build the scene, reset it, a 0.5 s still start,
the scoop with a 2 s hold, recorded at 30 Hz 320x240 into a temporary folder. The time
counts everything from the scene build to the closed file.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from collector.expert.demos import DemosConfig, make_demos


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=4)
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        config = DemosConfig(folder=Path(folder), episodes=arguments.episodes, positions=("P1",))
        start_s = time.perf_counter()
        summary = make_demos(config, progress=False)
        elapsed_s = time.perf_counter() - start_s
    frames = sum(episode.frame_count for _, episode in summary.episodes)
    simulated_s = frames / config.expert.camera_hz
    print(
        f"{len(summary.episodes)} episodes, {simulated_s:.1f} s simulated in {elapsed_s:.1f} s "
        f"(real-time factor {simulated_s / elapsed_s:.2f}), mean score "
        f"{summary.overall.mean_score:.2f}, mean in spoon {summary.overall.mean_in_spoon:.1f}"
    )
    print(f"expert episodes per minute: {len(summary.episodes) * 60 / elapsed_s:.1f}")


if __name__ == "__main__":
    main()
