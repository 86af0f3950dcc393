"""Synthetic labeled recordings for the model tests: a bowl-like blob at a per-episode place
on a noisy table with a distractor, and joint trajectories that head for the bowl.

Labels are made the way a person's pipeline makes them: the labeler pre-annotates every
frame from the recording's ground-truth bowl box, and the frames are verified. Recordings
without ground truth (a real camera and arm) get their boxes saved through the labeler's
store, as a person draws them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from avil_model.config import NetworkConfig, TrainConfig
from avil_model.training.train import RunResult, train
from collector.recording import contract
from collector.recording.codecs import GROUND_TRUTH_TOPICS
from collector.recording.types import BoxPx, FoodState, SpoonTipPose
from collector.recording.writer import EpisodeWriter
from collector.sim.scene_config import SceneConfig
from labeler.annotation import DEFAULT_CLASS, BoxSource, LabeledBox
from labeler.preannotate import preannotate_from_ground_truth, verify_frames
from labeler.recording_paths import recording_id
from labeler.sqlite_store import SqliteLabelStore, default_db_path
from tests.recording_helpers import camera, writer_config

WIDTH_PX, HEIGHT_PX = 64, 48  # camera frames
BOWL_RADII_PX = (9.0, 6.0)  # the blob's half width and half height
TINY_NETWORK = NetworkConfig(image_width_px=32, image_height_px=24, conv_widths=(8, 8, 8, 8))
TIP = SpoonTipPose((0.3, 0.1, 0.2), (0.0, 0.0, 0.0, 1.0))
FOOD = FoodState(10, 0, 0, 0)


def bowl_centre_px(episode: int) -> tuple[float, float]:
    """A different, seeded bowl place per episode, the whole blob inside the image."""
    rng = np.random.default_rng(1000 + episode)
    rx, ry = BOWL_RADII_PX
    return float(rng.uniform(rx + 2, WIDTH_PX - rx - 2)), float(
        rng.uniform(ry + 2, HEIGHT_PX - ry - 2)
    )


def frame_rgb(episode: int, frame: int) -> np.ndarray:
    """Noisy grey-green table, a red distractor square, a white bowl with a dark rim."""
    rng = np.random.default_rng(episode * 10_000 + frame)
    y, x = np.mgrid[0:HEIGHT_PX, 0:WIDTH_PX]
    rgb = np.stack([60 + x, 90 + y, np.full_like(x, 70)], -1).astype(np.float64)
    rgb += rng.normal(0, 12, rgb.shape)
    dx, dy = rng.integers(0, WIDTH_PX - 8), rng.integers(0, HEIGHT_PX - 8)
    rgb[dy : dy + 8, dx : dx + 8] = (200, 40, 40)
    cx, cy = bowl_centre_px(episode)
    rx, ry = BOWL_RADII_PX
    radius = np.sqrt(((x + 0.5 - cx) / rx) ** 2 + ((y + 0.5 - cy) / ry) ** 2)
    rgb[radius <= 1.0] = (70, 70, 80)
    rgb[radius <= 0.8] = (235, 235, 225)
    return np.clip(rgb, 0, 255).astype(np.uint8)


def joints_rad(episode: int, frame: int, frame_count: int) -> np.ndarray:
    """From a fixed start towards a target that depends on the bowl place."""
    cx, cy = bowl_centre_px(episode)
    target = np.array([cx / WIDTH_PX - 0.5, cy / HEIGHT_PX - 0.5, 0.3, -0.2, 0.1, 0.0])
    progress = frame / (frame_count - 1)
    start = np.array([0.0, -1.2, 1.5, -1.8, -1.57, 0.0])
    return start + (3 * progress**2 - 2 * progress**3) * target


def bowl_box(episode: int) -> BoxPx:
    cx, cy = bowl_centre_px(episode)
    rx, ry = BOWL_RADII_PX
    return BoxPx(cx - rx, cy - ry, cx + rx, cy + ry)


def write_labeled_recordings(
    folder: Path,
    episodes: int = 8,
    frames: int = 24,
    scene: SceneConfig | None = None,
    label: bool = True,
    first_episode: int = 0,
    camera_hz: float = contract.DEFAULT_CAMERA_HZ,
    control_hz: float = contract.DEFAULT_CONTROL_HZ,
    ground_truth: bool = True,
) -> list[Path]:
    """`episodes` recordings in `folder`, recorded at `camera_hz` and `control_hz`, labeled
    and verified through the labeler; with `ground_truth=False` they have no ground-truth
    topics and their boxes are hand-made."""
    folder.mkdir(parents=True, exist_ok=True)
    scene = scene or SceneConfig(bowl="TG", food="granular", position="P1")
    paths = []
    for episode in range(first_episode, first_episode + episodes):
        config = writer_config(
            folder,
            f"ep{episode:03d}",
            scene_config=scene.to_dict(),
            camera=camera(WIDTH_PX, HEIGHT_PX),
            camera_hz=camera_hz,
            control_hz=control_hz,
            log_time_start_ns=0,
            ground_truth_topics=GROUND_TRUTH_TOPICS if ground_truth else (),
        )
        truth = {"bowl_box": bowl_box(episode), "spoon_tip": TIP, "food_state": FOOD}
        with EpisodeWriter(config) as writer:
            for frame in range(frames):
                writer.write_frame(
                    frame,
                    rgb=frame_rgb(episode, frame),
                    joint_positions_rad=joints_rad(episode, frame, frames),
                    **(truth if ground_truth else {}),
                )
            path = writer.close()
        if label and ground_truth:
            preannotate_from_ground_truth(folder, path)
            verify_frames(folder, path)
        elif label:
            save_hand_boxes(folder, path, bowl_box(episode), frames)
        paths.append(path)
    return paths


def save_hand_boxes(folder: Path, path: Path, box: BoxPx, frames: int) -> None:
    """`box` saved and verified on every frame, as a person saves it in the labeler."""
    hand_box = LabeledBox(box, DEFAULT_CLASS, BoxSource.HAND)
    with SqliteLabelStore(default_db_path(folder)) as store:
        for frame in range(frames):
            store.save(recording_id(folder, path), frame, [hand_box], verified=True, base_version=0)


def tiny_config(recordings: Path, output: Path, **overrides: object) -> TrainConfig:
    """A run that trains in seconds on 2 shared cores."""
    values: dict[str, object] = {
        "recordings": recordings,
        "output": output,
        "network": TINY_NETWORK,
        "stage1_epochs": 3,
        "stage2_epochs": 3,
        "stage1_lr": 3e-3,
        "stage2_lr": 1e-3,
        "device": "cpu",
        "threads": 1,
        "validation_fraction": 0.25,
    }
    values.update(overrides)
    return TrainConfig(**values)  # type: ignore[arg-type]


def train_at_camera_hz(root: Path, camera_hz: float) -> RunResult:
    """A finished 1+1-epoch run in `root/run` on 3 recordings made at `camera_hz`."""
    recordings = root / "recordings"
    write_labeled_recordings(recordings, episodes=3, frames=12, camera_hz=camera_hz)
    return train(tiny_config(recordings, root / "run", stage1_epochs=1, stage2_epochs=1))
