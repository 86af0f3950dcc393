"""Synthetic episodes for the recording benchmarks.

Frames are a smooth colour ramp plus Gaussian noise, the noise chosen so that JPEG at
quality 90 comes out at the sizes of rendered scene frames (about 16 KiB at 320x240 and
42 KiB at 640x480): JPEG time and file size depend mostly on that.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from collector.recording.types import BoxPx, FoodState, SpoonTipPose
from collector.recording.writer import EpisodeWriter, EpisodeWriterConfig
from collector.sim.camera import intrinsics_from_config
from collector.sim.scene_config import CameraConfig, SceneConfig

CAMERA_HZ = 30.0
NOISE_SIGMA_BY_WIDTH_PX = {320: 5.5, 640: 4.0}
DISTINCT_FRAMES = 30  # made once and cycled, so frame synthesis is not timed


def synthetic_frames(width_px: int, height_px: int) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    y, x = np.mgrid[0:height_px, 0:width_px]
    ramp = np.stack(
        [
            x * 200 / width_px + 30,
            y * 180 / height_px + 40,
            (x + y) * 100 / (width_px + height_px) + 80,
        ],
        -1,
    )
    sigma = NOISE_SIGMA_BY_WIDTH_PX[width_px]
    return [
        np.clip(ramp + rng.normal(0, sigma, ramp.shape), 0, 255).astype(np.uint8)
        for _ in range(DISTINCT_FRAMES)
    ]


def write_episode(
    folder: Path,
    name: str,
    width_px: int,
    height_px: int,
    frame_count: int,
    box_at: Callable[[int], BoxPx] | None = None,
) -> float:
    """Write `frame_count` frames, the bowl box of frame i `box_at(i)` (default: a fixed
    box); return the wall time of the writing alone (s)."""
    frames = synthetic_frames(width_px, height_px)
    scene = SceneConfig(camera=CameraConfig(width_px=width_px, height_px=height_px))
    config = EpisodeWriterConfig(
        folder=folder,
        name=name,
        operator="expert:benchmark",
        scene_config=scene.to_dict(),
        camera=intrinsics_from_config(scene.camera),
        camera_hz=CAMERA_HZ,
    )
    fixed_box = BoxPx(0.3 * width_px, 0.4 * height_px, 0.6 * width_px, 0.7 * height_px)
    start_s = time.perf_counter()
    with EpisodeWriter(config) as writer:
        for index in range(frame_count):
            writer.write_frame(
                index,
                rgb=frames[index % DISTINCT_FRAMES],
                joint_positions_rad=np.full(6, 0.01 * index),
                bowl_box=fixed_box if box_at is None else box_at(index),
                spoon_tip=SpoonTipPose((0.1, 0.4, 0.2), (0.0, 0.0, 0.0, 1.0)),
                food_state=FoodState(index % 10, 150, 0, 0),
            )
        writer.close()
    return time.perf_counter() - start_s
