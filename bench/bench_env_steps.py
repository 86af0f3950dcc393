"""Gymnasium environment steps per second against the bare rollout, on the same scene.

Both step one camera frame at a time with 320 × 240 image observations and hold the arm at
its start pose (so neither trial ends before its timeout): `run_rollout` with a policy that
looks at every frame, and `gymnasium.make("avil/Scoop-v0")` (with Gymnasium's checker and
order wrappers) stepped with the same targets. The scene is built and settled, and its
renderer made, before the clock starts. Each is timed `ROUNDS` times, alternating, and the
fastest round counts, by wall time and by this process's CPU time (all its threads, the
software renderer's included): on a shared machine the CPU time is the steadier figure of
the work a step costs. The goal: the environment costs under 5 % over the rollout.
`python bench/bench_env_steps.py [SECONDS]`, simulated seconds per round (default 4).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import gymnasium
import numpy as np

import collector.env
from avil_model.evaluation.rollout import Observation, RolloutConfig, run_rollout
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.station import SimStation
from collector.station import StationDescription
from collector.station.trial import TrialConfig

ROUNDS = 3
CONDITION = {"bowl": "PS", "food": "liquid", "position": "P2", "distractors": True}
SCENE = "PS/liquid/P2 with distractors"


class LooksAndHolds:
    """Takes the camera image every frame and holds the start pose."""

    needs_camera = True

    def start(self, station: StationDescription, joint_targets_rad: np.ndarray) -> None:
        self._hold_rad = np.array(joint_targets_rad)

    def act(self, observation: Observation) -> np.ndarray:
        assert observation.rgb is not None and observation.rgb.shape == (240, 320, 3)
        return self._hold_rad


def timed(run: Callable[[], int]) -> tuple[float, float]:
    """(steps per wall second, steps per CPU second) of `run`, which returns its steps."""
    wall_s, cpu_s = time.perf_counter(), time.process_time()
    steps = run()
    return steps / (time.perf_counter() - wall_s), steps / (time.process_time() - cpu_s)


def rollout_rates(env: gymnasium.Env, timeout_s: float) -> tuple[float, float]:
    """The bare rollout on the scene of the environment's first trial."""
    scene = build_scene(env.unwrapped.station.scene.config)
    with SimStation(FeedingSim(scene)) as station:
        station.capture_frame(0)  # its renderer made, as the environment's reset makes it

        def run() -> int:
            result = run_rollout(station, LooksAndHolds(), RolloutConfig(timeout_s=timeout_s))
            return round(result.duration_s * station.camera_hz)

        return timed(run)


def env_rates(env: gymnasium.Env) -> tuple[float, float]:
    env.reset(seed=0)
    hold_rad = env.unwrapped.station.joint_targets_rad

    def run() -> int:
        steps, done = 0, False
        while not done:
            observation, _, terminated, truncated, _ = env.step(hold_rad)
            assert observation["image"].shape == (240, 320, 3)
            steps, done = steps + 1, terminated or truncated
        return steps

    return timed(run)


def fastest(rates: list[tuple[float, float]]) -> tuple[float, float]:
    """The highest wall rate and the highest CPU rate of the rounds."""
    return max(wall for wall, _ in rates), max(cpu for _, cpu in rates)


def main() -> None:
    timeout_s = float(sys.argv[1]) if len(sys.argv) > 1 else 4.0
    env = gymnasium.make(
        collector.env.SCOOP_ENV_ID, **CONDITION, trial=TrialConfig(timeout_s=timeout_s)
    )
    env.reset(seed=0)
    rollout, stepped = [], []
    for _ in range(ROUNDS):
        rollout.append(rollout_rates(env, timeout_s))
        stepped.append(env_rates(env))
    env.close()
    for name, rates in (("rollout", rollout), ("environment", stepped)):
        print(f"{name} steps/s, wall / CPU: {', '.join(f'{w:.1f} / {c:.1f}' for w, c in rates)}")
    (bare_wall, bare_cpu), (env_wall, env_cpu) = fastest(rollout), fastest(stepped)
    print(
        f"{SCENE}, 320x240 images, {timeout_s * 30:.0f} steps a round: environment "
        f"{env_wall:.1f} steps/s ({env_cpu:.1f} per CPU s), bare rollout {bare_wall:.1f} "
        f"({bare_cpu:.1f}); the environment costs {(1 - env_wall / bare_wall) * 100:+.1f} % "
        f"wall, {(1 - env_cpu / bare_cpu) * 100:+.1f} % CPU"
    )


if __name__ == "__main__":
    main()
