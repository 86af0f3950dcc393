"""Episodes read from a recordings folder: frames decoded once at the training resolution.

Each recording is one episode. Its camera frames are decoded and resized once into a uint8
tensor, so epochs never decode JPEGs again; the joint vector of a frame is the one recorded
at the frame's timestamp (the recording contract pairs them exactly). Labeled frames carry
the bowl mask resized to the training resolution and the labeled boxes in normalized image
coordinates. Every episode of a training run shares one camera rate, control rate and set
of camera intrinsics (`TrainingCamera`); a recording that differs is refused before any
training.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch

from avil_model.config import ConditionFilter, NetworkConfig
from avil_model.data.labels import FrameLabel, recording_labels
from avil_model.data.training_camera import TrainingCamera
from avil_model.errors import TrainingInputError
from collector.recording import contract
from collector.recording.reader import Recording, open_recording
from collector.recording.types import RecordingError

LabelSource = Callable[[Path, Path], dict[int, FrameLabel]]
"""(recordings_folder, recording_path) -> labels by frame index."""


@dataclass(frozen=True)
class Episode:
    """One recording, decoded at the training resolution."""

    path: Path
    scene_config: dict[str, Any]
    images: torch.Tensor  # (frames, 3, height_px, width_px) uint8 RGB
    joints_rad: np.ndarray  # (frames, 6), contract.JOINT_NAMES order
    masks: dict[int, np.ndarray]  # frame -> (height_px, width_px) uint8 0/1
    boxes_norm: dict[int, np.ndarray]  # frame -> (boxes, 4) x_min, y_min, x_max, y_max in [0, 1]

    def __len__(self) -> int:
        return int(self.images.shape[0])


@dataclass(frozen=True)
class LoadedEpisodes:
    """The episodes of a recordings folder and the camera they were all recorded with."""

    episodes: list[Episode]
    camera: TrainingCamera


def recording_paths(folder: Path) -> list[Path]:
    """The finished recordings of `folder`, by name; a one-line error when there are none."""
    if not folder.is_dir():
        raise TrainingInputError(f"{folder}: no such folder of recordings")
    paths = sorted(
        path
        for path in folder.glob(f"*{contract.RECORDING_SUFFIX}")
        if not contract.is_partial(path)
    )
    if not paths:
        partials = len(list(folder.glob(f"*{contract.PARTIAL_SUFFIX}")))
        hint = f" ({partials} partial: run `avil-recordings recover {folder}`)" if partials else ""
        raise TrainingInputError(
            f"{folder}: no recordings (*{contract.RECORDING_SUFFIX}){hint}; record episodes first"
        )
    return paths


def load_episodes(
    folder: Path,
    network: NetworkConfig,
    conditions: ConditionFilter,
    label_source: LabelSource,
) -> LoadedEpisodes:
    """Every recording of `folder` whose scene matches `conditions`, decoded and labeled;
    a recording whose camera rate, control rate or intrinsics differ from the first one's
    is a one-line error naming it, the field and both values."""
    episodes, skipped = [], Counter()
    camera: TrainingCamera | None = None
    for path in recording_paths(folder):
        try:
            with open_recording(path) as recording:
                scene = recording.scene_config
                if not conditions.accepts(scene):
                    skipped[f"{scene.get('bowl')}/{scene.get('food')}/{scene.get('position')}"] += 1
                    continue
                if camera is None:
                    camera = TrainingCamera.of_recording(recording)
                else:
                    _require_same_camera(camera, episodes[0].path, recording)
                episode = _decode(recording, network, label_source(folder, path))
                frame_numbers = [recording.frame_number(i) for i in range(len(recording))]
                episodes += contiguous_runs(episode, frame_numbers)
        except RecordingError as error:
            raise TrainingInputError(str(error)) from error
    if camera is None:
        found = ", ".join(f"{name} x{count}" for name, count in sorted(skipped.items()))
        raise TrainingInputError(
            f"{folder}: no recordings match the condition filters {conditions} (found {found})"
        )
    return LoadedEpisodes(episodes, camera)


def contiguous_runs(episode: Episode, frame_numbers: list[int]) -> list[Episode]:
    """`episode` cut where frames are missing (a recovered recording that lost a damaged
    chunk), so no joint history or target spans the gap; labels keep their frames."""
    cuts = [i for i in range(1, len(frame_numbers)) if frame_numbers[i] != frame_numbers[i - 1] + 1]
    if not cuts:
        return [episode]
    runs = []
    for start, stop in zip([0, *cuts], [*cuts, len(frame_numbers)], strict=True):
        runs.append(
            dataclasses.replace(
                episode,
                images=episode.images[start:stop],
                joints_rad=episode.joints_rad[start:stop],
                masks={i - start: m for i, m in episode.masks.items() if start <= i < stop},
                boxes_norm={
                    i - start: b for i, b in episode.boxes_norm.items() if start <= i < stop
                },
            )
        )
    return runs


def labeler_source(verified_only: bool) -> LabelSource:
    """Labels from the labeler's mask API."""

    def source(folder: Path, path: Path) -> dict[int, FrameLabel]:
        return recording_labels(folder, path, verified_only=verified_only)

    return source


def _require_same_camera(camera: TrainingCamera, first: Path, recording: Recording) -> None:
    differences = camera.differences(TrainingCamera.of_recording(recording))
    if differences:
        field = differences[0]
        raise TrainingInputError(
            f"{recording.path}: {field.name} is {field.theirs:g}, {first.name} has "
            f"{field.ours:g}; train on recordings of one camera, camera rate and control rate"
        )


def _decode(recording: Recording, network: NetworkConfig, labels: dict[int, FrameLabel]) -> Episode:
    size_px = (network.image_width_px, network.image_height_px)
    images = np.empty(
        (len(recording), network.image_height_px, network.image_width_px, 3), np.uint8
    )
    joints_rad = np.empty((len(recording), len(contract.JOINT_NAMES)), np.float64)
    for frame in recording.iter_frames():
        images[frame.index] = cv2.resize(frame.rgb(), size_px, interpolation=cv2.INTER_AREA)
        joints_rad[frame.index] = frame.joint_positions_rad
    width_px, height_px = recording.camera.width_px, recording.camera.height_px
    masks, boxes_norm = {}, {}
    for index, label in labels.items():
        if label.mask.shape != (height_px, width_px):
            raise TrainingInputError(
                f"{recording.path}: frame {index} mask is {label.mask.shape}, "
                f"the image is {(height_px, width_px)}"
            )
        small = cv2.resize(label.mask.astype(np.float32), size_px, interpolation=cv2.INTER_AREA)
        masks[index] = (small >= 0.5).astype(np.uint8)
        boxes_norm[index] = np.array(
            [
                [b.x_min / width_px, b.y_min / height_px, b.x_max / width_px, b.y_max / height_px]
                for b in label.boxes
            ],
            dtype=np.float32,
        ).reshape(-1, 4)
    return Episode(
        path=recording.path,
        scene_config=recording.scene_config,
        images=torch.from_numpy(images).permute(0, 3, 1, 2).contiguous(),
        joints_rad=joints_rad,
        masks=masks,
        boxes_norm=boxes_norm,
    )
