"""Real-time factor per food: physics + IK + camera rendering at 30 Hz, default resolution.

Each run is a full scripted scoop (approach, drag, lift, hold) in the TG and PL bowls at
P1, rendering every camera frame on the station's camera worker thread as a recording would.
Real-time factor = simulated seconds / wall seconds; the target is >= 1.0 on 2 cores.
Run on an otherwise idle machine: `python bench/bench_scene_realtime.py`.
"""

from __future__ import annotations

import time

import collector  # noqa: F401  (picks the offscreen GL backend)
from collector.expert.scoop import run_scoop
from collector.sim.conditions import FOODS
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation

CAMERA_HZ = 30.0


def realtime_factor(bowl: str, food: str, ik: SpoonIK) -> tuple[float, int]:
    scene = build_scene(SceneConfig(bowl=bowl, food=food, position="P1", seed=0))
    ticks_per_frame = round(scene.config.control_rate_hz / CAMERA_HZ)
    frames = 0
    with SimStation(FeedingSim(scene), CAMERA_HZ) as station:

        def on_tick() -> None:
            nonlocal frames
            if station.sim.ticks % ticks_per_frame == 0:
                station.request_frame(frames)
                frames += 1
            station.ready_frames()

        start_s = time.perf_counter()
        run_scoop(station, scene, ik, on_tick=on_tick)
        station.wait_for_frames()
        wall_s = time.perf_counter() - start_s
        return station.time_s / wall_s, scene.food_count


def main() -> None:
    ik = SpoonIK()
    worst = float("inf")
    for food in FOODS:
        for bowl in ("TG", "PL"):
            factor, pieces = realtime_factor(bowl, food, ik)
            worst = min(worst, factor)
            print(f"{bowl} {food:<10} {pieces:>4} pieces  real-time factor {factor:.2f}")
    print(f"worst real-time factor over foods (camera 30 Hz, 320x240): {worst:.2f}")


if __name__ == "__main__":
    main()
