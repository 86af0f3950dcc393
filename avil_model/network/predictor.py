"""The trained AVIL network for inference: an image and the joint history in, the next m
joint vectors out (execute the first, as in the paper's MPC-style loop).

    predictor = load_predictor(Path("runs/avil/checkpoint"))
    q_next_rad = predictor.predict(rgb, joint_history_rad)[0]

The predicted vectors are one camera frame apart: run the predictor at the camera rate,
control rate and camera of its training data, `predictor.training_camera`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import torch

from avil_model.checkpoint import read_model
from avil_model.config import NetworkConfig
from avil_model.data.samples import JointNormalization
from avil_model.data.training_camera import TRAINING_CAMERA_KEY, TrainingCamera
from avil_model.errors import CheckpointError
from avil_model.network.avil_network import AvilNetwork, attention_centroid, images_to_input
from avil_model.network.centroid_tracker import CentroidTracker
from collector.recording.contract import JOINT_COUNT


@dataclass(frozen=True)
class AttentionOutput:
    attention_map: np.ndarray  # (H, W) float32 in [0, 1] at the training resolution
    centroid_xy: np.ndarray  # (2,) normalized image coordinates, (0, 0) top-left


class AvilPredictor:
    """A loaded checkpoint on one device; `predict` runs batch 1 without gradients."""

    def __init__(
        self,
        network: AvilNetwork,
        normalization: JointNormalization,
        training_camera: TrainingCamera,
        device: torch.device,
    ) -> None:
        self.network = network.eval().requires_grad_(False)
        self.config: NetworkConfig = network.config
        self.normalization = normalization
        self.training_camera = training_camera  # the rates and intrinsics it was trained on
        self.device = device

    def predict(
        self,
        rgb: np.ndarray,
        joint_history_rad: np.ndarray,
        tracker: CentroidTracker | None = None,
    ) -> np.ndarray:
        """(m, 6) next joint positions in rad, contract.JOINT_NAMES order, from an RGB image
        (H, W, 3) uint8 of any size (resized like the training frames) and the last joint
        vectors (n, 6), oldest first; fewer than k are padded by repeating the first. With a
        `tracker` (frames of one rollout in order), f1's centroid is kept near the last
        frame's when it jumps (`CentroidTracker`); without, it is f1's own."""
        images = self.image_input(rgb)
        history = self._history(joint_history_rad)
        with torch.inference_mode():
            if tracker is None:
                predicted = self.network(images, history)
            else:
                predicted = self.network.head(tracker(self.network.attention(images)), history)
        return self.normalization.denormalize(predicted)[0].double().cpu().numpy()

    def attention(self, rgb: np.ndarray) -> AttentionOutput:
        """f1's attention map and centroid for one image."""
        with torch.inference_mode():
            logits = self.network.attention(self.image_input(rgb))
            centroid = attention_centroid(logits, self.config.argmax_tolerance)
        return AttentionOutput(
            torch.sigmoid(logits)[0, 0].cpu().numpy(), centroid[0].double().cpu().numpy()
        )

    def image_input(self, rgb: np.ndarray) -> torch.Tensor:
        """f1's input (1, 3, H, W) for an RGB image (H, W, 3) uint8 of any size."""
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {rgb.dtype} {rgb.shape}")
        size_px = (self.config.image_width_px, self.config.image_height_px)
        small = cv2.resize(rgb, size_px, interpolation=cv2.INTER_AREA)
        return images_to_input(torch.from_numpy(small).permute(2, 0, 1)[None], self.device)

    def _history(self, joint_history_rad: np.ndarray) -> torch.Tensor:
        history = np.asarray(joint_history_rad, dtype=np.float64)
        k = self.config.history_steps
        if history.ndim != 2 or history.shape[1] != JOINT_COUNT or not 1 <= len(history) <= k:
            raise ValueError(
                f"expected a joint history of 1..{k} vectors of 6, got {history.shape}"
            )
        padded = np.concatenate([np.repeat(history[:1], k - len(history), axis=0), history])
        normalized = self.normalization.normalize(padded)
        return torch.as_tensor(normalized, dtype=torch.float32, device=self.device)[None]


def load_predictor(checkpoint_dir: Path, device: str = "cpu") -> AvilPredictor:
    """The policy of a finished run's checkpoint folder (e.g. runs/avil/checkpoint).
    Loads no pickle; a checkpoint of another format version, robot or an unfinished run is
    a `CheckpointError` saying what to do."""
    weights, sidecar = read_model(Path(checkpoint_dir))
    progress = sidecar["progress"]
    if not progress["complete"]:
        raise CheckpointError(
            f"{checkpoint_dir}: training stopped at stage {progress['stage']} epoch "
            f"{progress['epoch']}; finish it with `avil-train ... --resume` before evaluating"
        )
    try:
        normalization = JointNormalization.from_dict(sidecar["normalization"])
        training_camera = TrainingCamera.from_dict(sidecar[TRAINING_CAMERA_KEY])
        network = AvilNetwork(
            NetworkConfig.from_dict(sidecar["network"]),
            torch.from_numpy(normalization.step_scale),
        )
        network.load_state_dict(weights)
    except (KeyError, TypeError, ValueError, RuntimeError) as error:
        raise CheckpointError(
            f"{checkpoint_dir}: weights and sidecar do not describe one AVIL network "
            f"({str(error).splitlines()[0]}); "
            "retrain with avil-train"
        ) from error
    torch_device = torch.device(device)
    network.to(torch_device, memory_format=torch.channels_last)
    return AvilPredictor(network, normalization, training_camera, torch_device)
