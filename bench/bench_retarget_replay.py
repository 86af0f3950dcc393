"""Whether retargeted demonstrations scoop: their joints replayed in the physics.

`python bench/bench_retarget_replay.py RECORDINGS [--episodes N] [--placements K]` takes
the first N recordings of a folder of simulated demos (every `len // N`-th one), retargets
each to K virtual bowl placements as `avil-train --stage2-retargets K` does (its default
region and seed), and replays both, the recorded joints and the retargeted ones, as joint
targets in a scene with the bowl standing where each was meant to be (no jitter, the
recording's food seed), then scores the food as a trial is scored. The last line is the
figure: the mean score of the retargeted replays beside that of the recorded ones.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from avil_model.config import ConditionFilter, NetworkConfig, TrainConfig
from avil_model.data.episodes import Episode, load_episodes
from avil_model.data.retarget import RetargetConfig, retarget_episodes
from collector.recording import contract
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.table_region import TableRegion

HOLD_S = 1.0  # the last joints held before scoring, as a trial holds the lifted spoon


def replay_score(
    episode: Episode, joints_rad: np.ndarray, bowl_xy_m: np.ndarray, ticks_per_frame: int
) -> float:
    """Score of `joints_rad` replayed as joint targets with the bowl at `bowl_xy_m`."""
    scene_config = SceneConfig.from_dict(episode.scene_config).with_bowl_at(bowl_xy_m)
    sim = FeedingSim(build_scene(scene_config))
    sim.follow(joints_rad, ticks_per_frame)
    sim.hold(HOLD_S)
    return sim.success_score()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recordings", type=Path)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--placements", type=int, default=4)
    args = parser.parse_args()
    defaults = TrainConfig(recordings=args.recordings)
    paths = sorted(args.recordings.glob(f"*{contract.RECORDING_SUFFIX}"))
    chosen = paths[:: max(1, len(paths) // args.episodes)][: args.episodes]
    with tempfile.TemporaryDirectory() as folder:
        for path in chosen:
            shutil.copy(path, folder)
        loaded = load_episodes(Path(folder), NetworkConfig(), ConditionFilter(), lambda *_: {})
    region = TableRegion(defaults.stage2_retarget_radius_m, defaults.stage2_retarget_bearing_deg)
    retarget = RetargetConfig(args.placements, region, seed=defaults.seed)
    started_s = time.perf_counter()
    retargeted = retarget_episodes(loaded.episodes, loaded.camera, retarget)
    print(
        f"retargeted {len(retargeted)} of {len(chosen) * args.placements} placements in "
        f"{time.perf_counter() - started_s:.1f} s"
    )
    ticks = round(loaded.camera.control_hz / loaded.camera.camera_hz)
    recorded_scores, retargeted_scores = [], []
    for episode in loaded.episodes:
        bowl_xy_m = np.asarray(episode.scene_config[contract.SCENE_KEY_PLACED_BOWL_XY])
        recorded_scores.append(replay_score(episode, episode.joints_rad, bowl_xy_m, ticks))
        print(f"{episode.path.name}: recorded joints replayed, score {recorded_scores[-1]:.2f}")
    for virtual in retargeted:
        episode = loaded.episodes[virtual.source_index]
        x_m, y_m = virtual.bowl_xy_m
        retargeted_scores.append(
            replay_score(episode, virtual.joints_rad, virtual.bowl_xy_m, ticks)
        )
        print(
            f"{episode.path.name} -> ({x_m:+.2f}, {y_m:+.2f}) m: score {retargeted_scores[-1]:.2f}"
        )
    print(
        f"retargeted replays score {np.mean(retargeted_scores):.2f} "
        f"({len(retargeted_scores)} replays), recorded replays {np.mean(recorded_scores):.2f}"
    )


if __name__ == "__main__":
    main()
