"""How well f1 attends to the bowl on labeled frames: centroid inside the box, mask IoU."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

MAP_THRESHOLD = 0.5  # the attention map binarized at this value for the IoU


@dataclass(frozen=True)
class AttentionQuality:
    """Over the labeled frames of a split."""

    centroid_in_box: float  # fraction of frames with boxes whose centroid lies in one; nan if none
    mask_iou: float  # mean IoU of (map >= 0.5) with the mask; an empty union counts as 1
    frames: int


def attention_quality(
    logits: torch.Tensor, masks: torch.Tensor, boxes_norm: list[np.ndarray], centroids: torch.Tensor
) -> AttentionQuality:
    """`logits` (L, 1, H, W), `masks` (L, 1, H, W) 0/1, `centroids` (L, 2) normalized."""
    predicted = torch.sigmoid(logits.float()) >= MAP_THRESHOLD
    labeled = masks.bool()
    intersection = (predicted & labeled).flatten(1).sum(1).float()
    union = (predicted | labeled).flatten(1).sum(1).float()
    iou = torch.where(union > 0, intersection / union.clamp(min=1), torch.ones_like(union))
    inside = [
        bool(_inside_any(centroid, boxes))
        for centroid, boxes in zip(centroids.cpu().numpy(), boxes_norm, strict=True)
        if len(boxes)
    ]
    return AttentionQuality(
        centroid_in_box=float(np.mean(inside)) if inside else float("nan"),
        mask_iou=float(iou.mean()) if len(iou) else float("nan"),
        frames=len(boxes_norm),
    )


def _inside_any(centroid_xy: np.ndarray, boxes: np.ndarray) -> np.bool_:
    x, y = centroid_xy
    return np.any((boxes[:, 0] <= x) & (x < boxes[:, 2]) & (boxes[:, 1] <= y) & (y < boxes[:, 3]))
