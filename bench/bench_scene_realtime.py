"""Real-time factor per food: physics + IK + camera rendering at 30 Hz, default resolution.

Each run is a full scripted scoop (approach, drag, lift, hold) in the TG and PL bowls at
P1, rendering every camera frame on the station's camera worker thread as a recording would.
Real-time factor = simulated seconds / wall seconds; the target is >= 1.0 on 2 cores.
Run on an otherwise idle machine: `python bench/bench_scene_realtime.py`; with
`--bowl free` the bowl is a free body, with `--bowl both` each scoop runs with a fixed bowl
and then a free one, side by side.
"""

from __future__ import annotations

import argparse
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
BOWL_CHOICES = {"fixed": ("fixed",), "free": ("free",), "both": ("fixed", "free")}


def realtime_factor(bowl: str, food: str, ik: SpoonIK, bowl_fixed: bool) -> tuple[float, int]:
    scene = build_scene(
        SceneConfig(bowl=bowl, food=food, position="P1", seed=0, bowl_fixed=bowl_fixed)
    )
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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bowl", choices=BOWL_CHOICES, default="fixed", help="fixed, free or both")
    mounts = BOWL_CHOICES[parser.parse_args().bowl]
    ik = SpoonIK()
    worst = dict.fromkeys(mounts, float("inf"))
    for food in FOODS:
        for bowl in ("TG", "PL"):
            for mount in mounts:
                factor, pieces = realtime_factor(bowl, food, ik, bowl_fixed=mount == "fixed")
                worst[mount] = min(worst[mount], factor)
                label = f"{bowl} {mount:<5} {food:<10} {pieces:>4} pieces"
                print(f"{label}  real-time factor {factor:.2f}")
    for mount, factor in worst.items():
        print(
            f"worst real-time factor over foods, {mount} bowl (camera 30 Hz, 320x240): {factor:.2f}"
        )


if __name__ == "__main__":
    main()
