"""What a run leaves for people: metrics CSV, loss curves and attention overlays as PNG."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import torch

METRICS_CSV = "metrics.csv"
LOSS_CURVES_PNG = "loss_curves.png"
ATTENTION_PNG = "attention_overlays.png"
METRIC_COLUMNS = (
    "stage",  # 1: attention (BCE), 2: action (MSE of normalized joints)
    "epoch",  # 0: before training
    "train_loss",
    "val_loss",
    "val_centroid_in_box",
    "val_mask_iou",
    "val_action_rmse_rad",
    "lr",
    "epoch_s",
)


def write_metrics(run_dir: Path, rows: list[dict[str, Any]]) -> Path:
    """All rows so far, replacing the file atomically."""
    path = run_dir / METRICS_CSV
    temp = path.with_suffix(".csv.tmp")
    with open(temp, "w", newline="") as stream:
        writer = csv.DictWriter(stream, METRIC_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({key: row.get(key, "") for key in METRIC_COLUMNS})
    os.replace(temp, path)
    return path


def plot_loss_curves(run_dir: Path, rows: list[dict[str, Any]]) -> Path:
    figure, axes = plt.subplots(1, 2, figsize=(10, 4))
    for axis, stage, title in zip(
        axes, (1, 2), ("stage 1: attention f1 (BCE)", "stage 2: action f2-f4 (MSE)"), strict=True
    ):
        stage_rows = [row for row in rows if row["stage"] == stage]
        for key, label in (("train_loss", "train"), ("val_loss", "validation")):
            points = [(row["epoch"], row[key]) for row in stage_rows if _finite(row.get(key))]
            if points:
                axis.plot(*zip(*points, strict=True), marker=".", label=label)
        axis.set(title=title, xlabel="epoch", ylabel="loss", yscale="log")
        if stage_rows:
            axis.legend()
    figure.tight_layout()
    path = run_dir / LOSS_CURVES_PNG
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def plot_attention(
    run_dir: Path,
    images: torch.Tensor,
    logits: torch.Tensor,
    boxes_norm: list[np.ndarray],
    centroids: torch.Tensor,
) -> Path:
    """Validation frames (N, 3, H, W) uint8 with their attention map, labeled box (green)
    and centroid (red cross), like the paper's qualitative figure."""
    count = len(images)
    columns = min(4, count)
    rows = math.ceil(count / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 2.6 * rows), squeeze=False)
    height_px, width_px = images.shape[-2:]
    attention = torch.sigmoid(logits.float())[:, 0].cpu().numpy()
    for axis in axes.flat:
        axis.axis("off")
    for i, axis in enumerate(axes.flat[:count]):
        axis.imshow(images[i].permute(1, 2, 0).cpu().numpy())
        axis.imshow(attention[i], cmap="jet", alpha=0.45, vmin=0.0, vmax=1.0)
        for x_min, y_min, x_max, y_max in boxes_norm[i]:
            axis.add_patch(
                plt.Rectangle(
                    (x_min * width_px - 0.5, y_min * height_px - 0.5),
                    (x_max - x_min) * width_px,
                    (y_max - y_min) * height_px,
                    fill=False,
                    edgecolor="lime",
                    linewidth=1.5,
                )
            )
        x, y = centroids[i].tolist()
        axis.plot(x * width_px - 0.5, y * height_px - 0.5, "rx", markersize=10, mew=2)
    figure.tight_layout()
    path = run_dir / ATTENTION_PNG
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def _finite(value: Any) -> bool:
    return isinstance(value, float | int) and math.isfinite(value)
