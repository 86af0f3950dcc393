"""The two training stages as `loop.Stage`s: f1 against masks, then f2-f4 on frozen centroids."""

from __future__ import annotations

import contextlib
import math

import torch
import torch.nn.functional as F
from torch import nn

from avil_model.config import TrainConfig
from avil_model.data.bowl_paint import BowlPaint
from avil_model.data.centroid_anchor import anchored_offsets
from avil_model.data.clutter_paste import ClutterPaste
from avil_model.data.colour_jitter import ColourJitter
from avil_model.data.history_slowdown import HistorySlowdown
from avil_model.data.joint_offset import JointOffset
from avil_model.data.samples import JointNormalization, SplitSamples
from avil_model.data.zoom_jitter import ZoomJitter
from avil_model.network.avil_network import (
    ActionHead,
    SpatialAttention,
    attention_centroid,
    images_to_input,
)
from avil_model.training.loop import Stage
from avil_model.training.quality import AttentionQuality, attention_quality

EVAL_BATCH = 16  # frames per forward pass outside training (2x faster on CPU than 128: cache)


def autocast(device: torch.device, bf16: bool) -> contextlib.AbstractContextManager[None]:
    return torch.autocast(device.type, dtype=torch.bfloat16, enabled=bf16)


@torch.no_grad()
def attention_logits(
    attention: SpatialAttention, images: torch.Tensor, device: torch.device, bf16: bool
) -> torch.Tensor:
    """f1's logits (N, 1, H, W) float32 for uint8 images (N, 3, H, W), in eval batches."""
    chunks = []
    for start in range(0, len(images), EVAL_BATCH):
        with autocast(device, bf16):
            chunks.append(
                attention(images_to_input(images[start : start + EVAL_BATCH], device)).float()
            )
    if not chunks:
        return torch.zeros((0, 1, *images.shape[-2:]), device=device)
    return torch.cat(chunks).contiguous()


def validation_attention(
    attention: SpatialAttention, split: SplitSamples, config: TrainConfig, device: torch.device
) -> tuple[torch.Tensor, torch.Tensor, AttentionQuality]:
    """Logits, centroids and quality of f1 on the split's labeled frames."""
    logits = attention_logits(attention, split.images[split.labeled_frames], device, config.bf16)
    centroids = attention_centroid(logits, config.network.argmax_tolerance)
    masks = split.masks.to(device)
    return logits, centroids, attention_quality(logits, masks, split.boxes_norm, centroids)


def frame_centroids(
    attention: SpatialAttention, split: SplitSamples, config: TrainConfig, device: torch.device
) -> torch.Tensor:
    """(frames, 2) f1's centroid for each joint frame of the split: that of its image, on a
    retargeted episode's frames moved to where f1 would see its virtual bowl."""
    logits = attention_logits(attention, split.images, device, config.bf16)
    image_centroids = attention_centroid(logits, config.network.argmax_tolerance)
    offsets = anchored_offsets(image_centroids, split)
    return image_centroids[split.centroid_frames.to(device)] + offsets


def attention_stage(
    trained: nn.Module,
    attention: SpatialAttention,
    train: SplitSamples,
    validation: SplitSamples,
    config: TrainConfig,
    device: torch.device,
) -> Stage:
    """Stage 1: `trained` (f1, or f1 under DDP) with BCE of its logits against the masks,
    on samples zoomed, cluttered (unless `config.clutter` is off), their bowl painted and
    colour-jittered, unless `config.augment` is off."""
    zoom, clutter, paint, recolour = ZoomJitter(), ClutterPaste(), BowlPaint(), ColourJitter()

    def batch_loss(indices: torch.Tensor) -> torch.Tensor:
        images = images_to_input(train.images[train.labeled_frames[indices]], device)
        masks = train.masks[indices].to(device).float()
        if config.augment:
            images, masks = zoom(images, masks)
            if config.clutter:
                images = clutter(images, masks)
            images = recolour(paint(images, masks))
        with autocast(device, config.bf16):
            logits = trained(images)
        return F.binary_cross_entropy_with_logits(logits.float(), masks)

    def validate() -> dict[str, float]:
        if len(validation.labeled_frames) == 0:
            return {}
        logits, _, quality = validation_attention(attention, validation, config, device)
        masks = validation.masks.to(device).float()
        return {
            "val_loss": float(F.binary_cross_entropy_with_logits(logits, masks)),
            "val_centroid_in_box": quality.centroid_in_box,
            "val_mask_iou": quality.mask_iou,
        }

    return Stage(
        number=1,
        title="stage 1: attention",
        epochs=config.stage1_epochs,
        lr=config.stage1_lr,
        sample_count=len(train.labeled_frames),
        batch_loss=batch_loss,
        validate=validate,
    )


def action_stage(
    trained: nn.Module,
    head: ActionHead,
    attention: SpatialAttention,
    train: SplitSamples,
    validation: SplitSamples,
    normalization: JointNormalization,
    config: TrainConfig,
    device: torch.device,
) -> Stage:
    """Stage 2: `trained` (f2-f4, or them under DDP) with MSE of the normalized next m
    joint vectors, on centroids of the frozen f1 computed once per frame (their mean and
    std standardize f2's input) and joint histories slowed by `HistorySlowdown` and
    shifted by `JointOffset`; retargeted episodes' samples train beside the recorded ones."""
    attention.eval().requires_grad_(False)
    train_centroids = frame_centroids(attention, train, config, device)
    validation_centroids = frame_centroids(attention, validation, config, device)
    head.fit_centroid_scale(train_centroids[train.sample_frames])
    train_joints, validation_joints = train.joints.to(device), validation.joints.to(device)
    std_rad = torch.as_tensor(normalization.std_rad, dtype=torch.float32, device=device)
    joint_offset = JointOffset(
        config.stage2_joint_noise_rad,
        config.stage2_correction_frames,
        std_rad,
        config.network.future_steps,
    )
    slowdown = HistorySlowdown(config.stage2_slowed_fraction)

    def batch_loss(indices: torch.Tensor) -> torch.Tensor:
        history, target = joint_offset(
            slowdown(train_joints[train.history_frames[indices]]),
            train_joints[train.action_frames[indices]],
        )
        predicted = trained(train_centroids[train.sample_frames[indices]], history)
        return F.mse_loss(predicted, target)

    @torch.no_grad()
    def validate() -> dict[str, float]:
        predicted = head(
            validation_centroids[validation.sample_frames],
            validation_joints[validation.history_frames],
        )
        target = validation_joints[validation.action_frames]
        error_rad = (predicted - target) * std_rad
        return {
            "val_loss": float(F.mse_loss(predicted, target)),
            "val_action_rmse_rad": math.sqrt(float(error_rad.square().mean())),
        }

    return Stage(
        number=2,
        title="stage 2: action",
        epochs=config.stage2_epochs,
        lr=config.stage2_lr,
        sample_count=len(train.sample_frames),
        batch_loss=batch_loss,
        validate=validate,
    )
