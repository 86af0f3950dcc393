"""Scene camera frames per second by resolution (software OpenGL, fast visual settings).

Renders the TG bowl with granular food at P1 (170 pieces) and the distractors, the arm at
its start pose. Run on an otherwise idle machine: `python bench/bench_render_fps.py`.
"""

from __future__ import annotations

import time

import collector  # noqa: F401  (picks the offscreen GL backend)
from collector.sim.feeding_sim import FeedingSim
from collector.sim.render import SceneCamera
from collector.sim.scene import build_scene
from collector.sim.scene_config import CameraConfig, SceneConfig

RESOLUTIONS_PX = ((160, 120), (320, 240), (640, 480))
FRAMES = 120


def frames_per_second(width_px: int, height_px: int) -> float:
    config = SceneConfig(distractors=True, camera=CameraConfig(width_px, height_px))
    scene = build_scene(config)
    sim = FeedingSim(scene)
    with SceneCamera(scene) as camera:
        camera.render_rgb(sim.data)
        start_s = time.perf_counter()
        for _ in range(FRAMES):
            camera.render_rgb(sim.data)
        return FRAMES / (time.perf_counter() - start_s)


def main() -> None:
    results = {size: frames_per_second(*size) for size in RESOLUTIONS_PX}
    for (width, height), fps in results.items():
        print(f"{width}x{height}: {fps:.1f} frames/s")
    print("render fps " + ", ".join(f"{w}x{h} {fps:.0f}" for (w, h), fps in results.items()))


if __name__ == "__main__":
    main()
