"""The AVIL network: f1 spatial attention, f2 and f3 embeddings, f4 control MLP.

    h_t = f1(I_t)              the attention map's argmax plateau averaged: (x, y) in [0, 1]
    v_t = f2(h_t)              linear 2 -> 64 (h_t standardized by the training centroids)
    u_t = f3(p_t-k+1 .. p_t)   linear k*6 -> 64 (normalized joints)
    a_t:t+m = f4(v_t, u_t)     MLP 128 -> m*6 (normalized joints)

f1 is trained alone against bowl masks (stage 1) and then frozen; the centroid is not
differentiable, so stage 2 trains f2-f4 on centroids computed once.

As in the paper the head takes the last k joint positions and returns the next m, but f4's
output is parameterized around the present: it returns displacements p_t+i - p_t in units of
the demonstrations' per-frame motion s, and the head adds them to p_t. A frame moves a
joint by far less than the joints spread across the demonstrations, so absolute outputs
would err by about a frame's motion, and a policy that errs by its own step stalls or
drifts.

f2's input is standardized by the mean and std of the training centroids, kept as buffers
in the checkpoint. Raw, the centroid moves by a few hundredths within one position's
placement jitter, too small a signal beside the joints for the head to learn to follow the
bowl.
"""

from __future__ import annotations

import cv2
import numpy as np
import torch
from torch import nn

from avil_model.config import NetworkConfig
from collector.recording.contract import JOINT_COUNT


class SpatialAttention(nn.Module):
    """f1: four 3x3 convolutions (stride 1, padding 1, ReLU), channel-wise max and average
    pooling concatenated, a convolution and a sigmoid: one attention map per image."""

    def __init__(self, network: NetworkConfig) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        in_channels = 3
        for width in network.conv_widths:
            layers += [nn.Conv2d(in_channels, width, 3, stride=1, padding=1), nn.ReLU()]
            in_channels = width
        self.features = nn.Sequential(*layers)
        kernel_px = network.attention_kernel_px
        self.attention = nn.Conv2d(2, 1, kernel_px, stride=1, padding=kernel_px // 2)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """Attention logits (batch, 1, H, W) of images (batch, 3, H, W) in [0, 1]; the map
        is their sigmoid (stage 1 trains the logits with BCE for numerical stability)."""
        features = self.features(images)
        pooled = torch.cat(
            [features.amax(dim=1, keepdim=True), features.mean(dim=1, keepdim=True)], dim=1
        )
        return self.attention(pooled)


def attention_centroid(
    logits: torch.Tensor, tolerance: float, peak_region: torch.Tensor | None = None
) -> torch.Tensor:
    """(batch, 2) mean (x, y) of the map's argmax plateau: the locations where the map
    sigmoid(logits) is within `tolerance` of its maximum and joined to the maximum through
    such locations (8-connected); pixel centres in normalized coordinates, (0, 0) top-left.
    With `peak_region` (H, W) bool, the maximum is the region's, and its plateau may reach
    out of the region.

    Without the joining, a distractor that lights up almost as much as the bowl pulls the
    centroid half way to it."""
    attention = torch.sigmoid(logits.float())
    searched = attention if peak_region is None else attention.masked_fill(~peak_region, -1.0)
    peak = searched.amax(dim=(2, 3), keepdim=True)
    near_peak = (attention >= peak - tolerance)[:, 0].cpu().numpy().astype(np.uint8)
    at_peak = (searched == peak)[:, 0].cpu().numpy()
    plateau = np.zeros(near_peak.shape, np.float32)
    for index, (candidates, peaks) in enumerate(zip(near_peak, at_peak, strict=True)):
        _, labels = cv2.connectedComponents(candidates, connectivity=8)
        plateau[index] = np.isin(labels, labels[peaks])
    return weighted_mean_xy(torch.from_numpy(plateau)[:, None].to(logits.device))


def weighted_mean_xy(weights: torch.Tensor) -> torch.Tensor:
    """(batch, 2) mean (x, y) of the pixel centres of maps (batch, 1, H, W) weighted by
    them, in normalized coordinates, (0, 0) top-left; (0, 0) for an all-zero map."""
    xs, ys = pixel_centres_xy(*weights.shape[-2:], weights.device)
    grid_y, grid_x = torch.meshgrid(ys, xs, indexing="ij")
    coords = torch.stack([grid_x.flatten(), grid_y.flatten()], dim=1)
    flat = weights.flatten(1).float()
    return flat @ coords / flat.sum(dim=1, keepdim=True).clamp_min(1e-12)


def pixel_centres_xy(
    height_px: int, width_px: int, device: torch.device
) -> tuple[torch.Tensor, torch.Tensor]:
    """(W,) x and (H,) y of the pixel centres of an H x W map in normalized coordinates."""
    xs = (torch.arange(width_px, device=device) + 0.5) / width_px
    ys = (torch.arange(height_px, device=device) + 0.5) / height_px
    return xs, ys


class ActionHead(nn.Module):
    """f2, f3 and f4: centroid and joint history to the next m joint vectors.

    `step_scale` (6,) is one frame's displacement std in normalized joint units
    (`JointNormalization.step_scale`), fitted on the training data and kept in the
    checkpoint's sidecar."""

    def __init__(self, network: NetworkConfig, step_scale: torch.Tensor) -> None:
        super().__init__()
        self.future_steps = network.future_steps
        self.register_buffer("step_scale", step_scale.float().reshape(JOINT_COUNT), False)
        steps_ahead = torch.arange(1, network.future_steps + 1, dtype=torch.float32)
        self.register_buffer("steps_ahead", steps_ahead[:, None], False)
        self.register_buffer("centroid_mean", torch.full((2,), 0.5))
        self.register_buffer("centroid_std", torch.ones(2))
        self.visual_embedding = nn.Linear(2, network.embed_dim)
        self.proprioception_embedding = nn.Linear(
            network.history_steps * JOINT_COUNT, network.embed_dim
        )
        layers: list[nn.Module] = []
        in_features = 2 * network.embed_dim
        for _ in range(network.hidden_layers):
            layers += [nn.Linear(in_features, network.hidden_dim), nn.ReLU()]
            in_features = network.hidden_dim
        layers.append(nn.Linear(in_features, network.future_steps * JOINT_COUNT))
        self.control = nn.Sequential(*layers)

    def fit_centroid_scale(self, centroids: torch.Tensor) -> None:
        """Standardize f2's input by the training centroids' (batch, 2) mean and std."""
        self.centroid_mean.copy_(centroids.mean(dim=0))
        self.centroid_std.copy_(centroids.std(dim=0).clamp_min(1e-3))

    def forward(self, centroid: torch.Tensor, joint_history: torch.Tensor) -> torch.Tensor:
        """(batch, m, 6) normalized joints from centroids (batch, 2) and normalized joint
        histories (batch, k, 6), oldest first."""
        present = joint_history[:, -1]
        visual = self.visual_embedding((centroid - self.centroid_mean) / self.centroid_std)
        proprioception = self.proprioception_embedding(joint_history.flatten(1))
        displacement = self.control(torch.cat([visual, proprioception], dim=1))
        displacement = displacement.view(-1, self.future_steps, JOINT_COUNT)
        return present[:, None] + displacement * self.steps_ahead * self.step_scale


class AvilNetwork(nn.Module):
    """f1 followed by f2-f4; `step_scale` as `ActionHead`'s."""

    def __init__(self, network: NetworkConfig, step_scale: torch.Tensor) -> None:
        super().__init__()
        self.config = network
        self.attention = SpatialAttention(network)
        self.head = ActionHead(network, step_scale)

    def forward(self, images: torch.Tensor, joint_history: torch.Tensor) -> torch.Tensor:
        centroid = attention_centroid(self.attention(images), self.config.argmax_tolerance)
        return self.head(centroid, joint_history)


def images_to_input(images_uint8: torch.Tensor, device: torch.device) -> torch.Tensor:
    """uint8 (batch, 3, H, W) to float in [0, 1], channels_last (faster on CPU)."""
    return (
        images_uint8.to(device, non_blocking=True)
        .float()
        .div_(255.0)
        .contiguous(memory_format=torch.channels_last)
    )
