"""Where AVIL's cup goes in the bowl: its offset from the bowl's centre while it is down.

`python bench/bench_rollout_bowl_offset.py CHECKPOINT [POSITION] [FOOD]` runs closed-loop
AVIL rollouts of the TG bowl at POSITION (P1) with FOOD (liquid), seeds 1-8, and records the
cup body's (x, y) in the world frame whenever it is more than `DOWN_BELOW_RIM_M` below the
rim. Per trial it prints the bowl's placement jitter (its offset from the nominal position),
the cup's mean offset from the bowl's centre, the score and the pieces in the spoon; then
the slopes of the cup's x and y against the bowl's (1: follows its placement fully) and,
last, the mean distance of the cup from the bowl's centre in metres. For scale: the
expert's drag line runs at most 0.008 m sideways of the centre (`ScoopRanges`), 0.017 m
either side of it along the drag in TG.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from avil_model.evaluation.avil_rollout_policy import AvilRolloutPolicy
from avil_model.evaluation.rollout import Observation, run_rollout
from collector.sim.bowl import rim_height_m
from collector.sim.conditions import POSITIONS_M
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from collector.station import StationDescription

SEEDS = range(1, 9)
DOWN_BELOW_RIM_M = 0.02


class CupTracingPolicy(AvilRolloutPolicy):
    """The AVIL rollout policy, noting the cup's (x, y) each frame it is down in the bowl of
    `traced`, the simulation it runs on (the bench's privileged view, not the policy's)."""

    traced: FeedingSim

    def start(self, station: StationDescription, joint_targets_rad: np.ndarray) -> None:
        super().start(station, joint_targets_rad)
        self.down_xy_m: list[np.ndarray] = []

    def act(self, observation: Observation) -> np.ndarray:
        sim = self.traced
        cup_m = sim.data.xpos[sim.scene.cup_body_id]
        if cup_m[2] < rim_height_m(sim.scene.bowl) - DOWN_BELOW_RIM_M:
            self.down_xy_m.append(cup_m[:2].copy())
        return super().act(observation)


def main() -> None:
    if not 2 <= len(sys.argv) <= 4:
        raise SystemExit(__doc__)
    position = sys.argv[2] if len(sys.argv) > 2 else "P1"
    food = sys.argv[3] if len(sys.argv) > 3 else "liquid"
    policy = CupTracingPolicy.from_checkpoint(Path(sys.argv[1]))
    nominal_m = np.array(POSITIONS_M[position])
    jitters_m, offsets_m = [], []
    for seed in SEEDS:
        scene = build_scene(SceneConfig(bowl="TG", food=food, position=position, seed=seed))
        bowl_xy_m = scene.bowl_xy_m
        with SimStation(FeedingSim(scene)) as station:
            policy.traced = station.sim
            result = run_rollout(station, policy)
        if not policy.down_xy_m:
            print(f"seed {seed}: the cup never went {DOWN_BELOW_RIM_M} m below the rim")
            continue
        offset_m = np.mean(policy.down_xy_m, axis=0) - bowl_xy_m
        jitters_m.append(bowl_xy_m - nominal_m)
        offsets_m.append(offset_m)
        print(
            f"seed {seed}: bowl jitter {np.round(bowl_xy_m - nominal_m, 3)} m, cup from the "
            f"bowl's centre {np.round(offset_m, 3)} m, score {result.score:g}, "
            f"{result.in_spoon} in the spoon",
            flush=True,
        )
    print_placement_fit(jitters_m, offsets_m, f"TG at {position} with {food}")


def print_placement_fit(
    jitters_m: list[np.ndarray], offsets_m: list[np.ndarray], condition: str
) -> None:
    """The slope of the cup's x and y against the bowl's, then, last, the mean distance."""
    jitters, cups = np.array(jitters_m), np.array(jitters_m) + np.array(offsets_m)
    slopes = [np.polyfit(jitters[:, axis], cups[:, axis], 1)[0] for axis in (0, 1)]
    print(f"cup against bowl placement: slope x {slopes[0]:.2f}, y {slopes[1]:.2f}")
    print(
        f"{condition}: mean cup distance from the bowl's centre while down "
        f"{np.mean(np.linalg.norm(offsets_m, axis=1)):.3f} m"
    )


if __name__ == "__main__":
    main()
