"""Training samples: episodes split by episode, joint normalization, stage-1 and stage-2 sets.

A stage-2 sample at frame t of an episode is (image t, joints t-k+1..t, joints t+1..t+m);
at an episode's start the history repeats the first joint vector, and frames without m
future steps are no targets. Frames before the arm first moves are no samples either: a
recording that starts still (the expert's settle, a teleoperator reaching for the mouse)
would teach the policy that the start pose is a place to wait, and a policy that waits
there never leaves. A stage-1 sample is a labeled frame and its mask.

Retargeted episodes (`avil_model.data.retarget`) add frames of joints only: each one's
centroid is that of its source episode's image at the same frame, moved to where f1 would
see the virtual bowl (`avil_model.data.centroid_anchor`), so no image is stored twice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from avil_model.config import NetworkConfig
from avil_model.data.episodes import Episode
from avil_model.errors import TrainingInputError

MIN_JOINT_STD_RAD = 1e-3  # a joint that never moves is scaled as if it moved this much
MIN_STEP_STD_RAD = 1e-4  # the same floor for one frame's displacement
STILL_STEP_RAD = 1e-4  # a frame-to-frame change below this on every joint is standing still


@dataclass(frozen=True)
class JointNormalization:
    """Per-joint mean and standard deviation of the training split's joint positions, and
    the standard deviation of one frame's displacement p_t+1 - p_t, in rad."""

    mean_rad: np.ndarray  # (6,)
    std_rad: np.ndarray  # (6,)
    step_std_rad: np.ndarray  # (6,)

    @classmethod
    def fit(cls, episodes_joints_rad: list[np.ndarray]) -> JointNormalization:
        """From the (frames, 6) joint positions of each training episode."""
        joints_rad = np.concatenate(episodes_joints_rad)
        steps_rad = np.concatenate([np.diff(joints, axis=0) for joints in episodes_joints_rad])
        return cls(
            joints_rad.mean(axis=0),
            np.maximum(joints_rad.std(axis=0), MIN_JOINT_STD_RAD),
            np.maximum(steps_rad.std(axis=0), MIN_STEP_STD_RAD),
        )

    @property
    def step_scale(self) -> np.ndarray:
        """(6,) one frame's displacement std in normalized units: the action head's scale."""
        return self.step_std_rad / self.std_rad

    def normalize(self, joints_rad: np.ndarray) -> np.ndarray:
        return (joints_rad - self.mean_rad) / self.std_rad

    def denormalize(self, joints: torch.Tensor) -> torch.Tensor:
        """Normalized joints (..., 6) back to rad."""
        mean_rad = torch.as_tensor(self.mean_rad, dtype=joints.dtype, device=joints.device)
        std_rad = torch.as_tensor(self.std_rad, dtype=joints.dtype, device=joints.device)
        return joints * std_rad + mean_rad

    def to_dict(self) -> dict[str, list[float]]:
        return {
            "mean_rad": self.mean_rad.tolist(),
            "std_rad": self.std_rad.tolist(),
            "step_std_rad": self.step_std_rad.tolist(),
        }

    @classmethod
    def from_dict(cls, values: dict[str, list[float]]) -> JointNormalization:
        return cls(
            np.asarray(values["mean_rad"]),
            np.asarray(values["std_rad"]),
            np.asarray(values["step_std_rad"]),
        )


@dataclass(frozen=True)
class RetargetedEpisode:
    """A training episode's joints moved to a virtual bowl placement."""

    source_index: int  # the episode (in the list given to `build_split`) it was made from
    bowl_xy_m: np.ndarray  # (2,) where its virtual bowl stands, robot base frame
    joints_rad: np.ndarray  # (frames, 6), as many frames as the source
    bowl_image_norm: np.ndarray  # (2,) the virtual bowl's centre in the image, normalized
    source_image_norm: np.ndarray  # (2,) the source episode's bowl centre, likewise


@dataclass(frozen=True)
class SplitSamples:
    """The frames of one split (train or validation) and the samples over them. Images
    are the recorded episodes' frames; joints are theirs followed by the retargeted
    episodes' frames, each joint frame's centroid that of image `centroid_frames`, moved on
    a retargeted episode's frames (`retarget_rows`) as `centroid_anchor` says."""

    images: torch.Tensor  # (images, 3, H, W) uint8
    joints: torch.Tensor  # (frames, 6) float32, normalized
    centroid_frames: torch.Tensor  # (frames,) the image whose centroid each frame takes
    retarget_rows: torch.Tensor  # (frames,) the retargeted episode of each frame, -1: none
    first_images: torch.Tensor  # (episodes,) each recorded episode's first image
    retargeted: tuple[RetargetedEpisode, ...]
    sample_frames: torch.Tensor  # (samples,) frame of each stage-2 sample
    history_frames: torch.Tensor  # (samples, k) frames of the state, oldest first
    action_frames: torch.Tensor  # (samples, m) frames of the action
    labeled_frames: torch.Tensor  # (labeled,) frames with a mask
    masks: torch.Tensor  # (labeled, 1, H, W) uint8
    boxes_norm: list[np.ndarray]  # per labeled frame, (boxes, 4) normalized
    episode_names: tuple[str, ...]


def split_episodes(
    episodes: list[Episode], validation_fraction: float, seed: int
) -> tuple[list[Episode], list[Episode]]:
    """Train and validation episodes: a seeded shuffle, at least one episode each."""
    if len(episodes) < 2:
        raise TrainingInputError(
            f"{episodes[0].path.parent}: {len(episodes)} episode; training splits train and "
            "validation by episode and needs at least 2 recordings"
        )
    order = np.random.default_rng(seed).permutation(len(episodes))
    validation_count = min(len(episodes) - 1, max(1, round(validation_fraction * len(episodes))))
    validation = sorted(order[:validation_count])
    return (
        [episodes[i] for i in sorted(order[validation_count:])],
        [episodes[i] for i in validation],
    )


def first_motion_frame(joints_rad: np.ndarray) -> int:
    """The last frame before the arm first moves (0 when it moves at once); the frame count
    when it never moves."""
    moving = np.abs(np.diff(joints_rad, axis=0)).max(axis=1, initial=0.0) >= STILL_STEP_RAD
    return int(np.argmax(moving)) if moving.any() else len(joints_rad)


def build_split(
    episodes: list[Episode],
    network: NetworkConfig,
    normalization: JointNormalization,
    retargeted: list[RetargetedEpisode] | None = None,
    sample_ends: list[int] | None = None,
) -> SplitSamples:
    """Concatenate the episodes' frames, then the retargeted episodes' joints, and index
    their samples; with `sample_ends` (one per episode, then per retargeted episode), no
    sample starts at or after its trajectory's end frame (`avil_model.data.final_hold`)."""
    k, m = network.history_steps, network.future_steps
    sample_frames, history, actions, labeled, masks, boxes = [], [], [], [], [], []
    image_starts = np.cumsum([0] + [len(episode) for episode in episodes])
    sources = [(np.arange(len(episode)) + image_starts[i]) for i, episode in enumerate(episodes)]
    rows = [np.full(len(episode), -1) for episode in episodes]
    trajectories = [episode.joints_rad for episode in episodes]
    for row, virtual in enumerate(retargeted or []):
        sources.append(np.arange(len(virtual.joints_rad)) + image_starts[virtual.source_index])
        rows.append(np.full(len(virtual.joints_rad), row))
        trajectories.append(virtual.joints_rad)
    ends = [len(joints_rad) for joints_rad in trajectories] if sample_ends is None else sample_ends
    if len(ends) != len(trajectories):
        raise ValueError(f"{len(ends)} sample ends for {len(trajectories)} trajectories")
    offset = 0
    for joints_rad, end in zip(trajectories, ends, strict=True):
        frame_count = len(joints_rad)
        for t in range(first_motion_frame(joints_rad), min(end, frame_count - m)):
            sample_frames.append(offset + t)
            history.append([offset + max(0, t - k + 1 + i) for i in range(k)])
            actions.append([offset + t + 1 + i for i in range(m)])
        offset += frame_count
    for episode, start in zip(episodes, image_starts[:-1], strict=True):
        for index in sorted(episode.masks):
            labeled.append(start + index)
            masks.append(episode.masks[index])
            boxes.append(episode.boxes_norm[index])
    height_px, width_px = network.image_height_px, network.image_width_px
    joints_rad = np.concatenate(trajectories)
    return SplitSamples(
        images=torch.cat([episode.images for episode in episodes]),
        joints=torch.as_tensor(normalization.normalize(joints_rad), dtype=torch.float32),
        centroid_frames=torch.as_tensor(np.concatenate(sources), dtype=torch.long),
        retarget_rows=torch.as_tensor(np.concatenate(rows), dtype=torch.long),
        first_images=torch.as_tensor(image_starts[:-1], dtype=torch.long),
        retargeted=tuple(retargeted or ()),
        sample_frames=torch.tensor(sample_frames, dtype=torch.long),
        history_frames=torch.tensor(history, dtype=torch.long).reshape(-1, k),
        action_frames=torch.tensor(actions, dtype=torch.long).reshape(-1, m),
        labeled_frames=torch.tensor(labeled, dtype=torch.long),
        masks=torch.from_numpy(np.stack(masks)[:, None]).contiguous()
        if masks
        else torch.zeros((0, 1, height_px, width_px), dtype=torch.uint8),
        boxes_norm=boxes,
        episode_names=tuple(episode.path.name for episode in episodes),
    )
