"""Configs of the AVIL network and of a training run, as dataclasses with units in comments.

Defaults follow the paper (k=4, m=2, 64-d embeddings, Adam 1e-4, batch 8, cosine schedule,
200 epochs per stage) except where the paper leaves a choice open:

- 96x72 training images keep the camera's 4:3 aspect and keep the paper's schedule (200 +
  200 epochs on 1,304 frames) under 20 minutes on 2 CPU cores; f1 keeps the full resolution
  through its four layers, so its cost grows with the pixel count
  (`bench/bench_train_resolution.py`, `bench/bench_train_schedule.py`).
- f1 widths 16-16-16-16: wider layers cost time in proportion, and an 8-wide first layer is
  no faster (AVX-512 blocks are 16 floats).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from collector.recording import contract


@dataclass(frozen=True)
class NetworkConfig:
    """The shape of the AVIL network (f1 spatial attention, f2/f3 embeddings, f4 MLP)."""

    image_width_px: int = 96  # training resolution; camera frames are resized to it
    image_height_px: int = 72
    conv_widths: tuple[int, int, int, int] = (16, 16, 16, 16)  # f1's four 3x3 convolutions
    attention_kernel_px: int = 7  # the conv after max+avg pooling (CBAM's size)
    # Map values within this of the max, and joined to it, count as argmax; their mean is
    # the centroid. A tight tolerance leaves a few pixels beside the bowl's centre; at 0.3
    # (the map peaks near 0.8 on the bowl) the set is the predicted bowl
    # (bench/bench_attention_centroid.py measures the centroid's error per tolerance).
    argmax_tolerance: float = 0.3
    history_steps: int = 4  # k: joint vectors in the state
    future_steps: int = 2  # m: joint vectors predicted
    embed_dim: int = 64  # f2 and f3 output size
    hidden_dim: int = 256  # f4's hidden layers
    hidden_layers: int = 2

    def __post_init__(self) -> None:
        if len(self.conv_widths) != 4 or min(self.conv_widths) < 1:
            raise ValueError(f"conv_widths must be four positive ints, got {self.conv_widths}")
        if self.image_width_px < 8 or self.image_height_px < 8:
            raise ValueError("the training resolution must be at least 8x8 px")
        if self.history_steps < 1 or self.future_steps < 1:
            raise ValueError("history_steps and future_steps must be >= 1")
        if self.attention_kernel_px % 2 != 1:
            raise ValueError("attention_kernel_px must be odd")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> NetworkConfig:
        return cls(**{**values, "conv_widths": tuple(values["conv_widths"])})


@dataclass(frozen=True)
class ConditionFilter:
    """Which recordings to train on, by their scene conditions; empty means any."""

    bowls: tuple[str, ...] = ()  # e.g. ("TG",), collector.sim.conditions.BOWLS names
    foods: tuple[str, ...] = ()  # e.g. ("granular",)
    positions: tuple[str, ...] = ()  # e.g. ("P1", "P2")

    def accepts(self, scene_config: dict[str, Any]) -> bool:
        return all(
            not wanted or scene_config.get(key) in wanted
            for key, wanted in zip(
                contract.CONDITION_KEYS, (self.bowls, self.foods, self.positions), strict=True
            )
        )


@dataclass(frozen=True)
class TrainConfig:
    """One training run: data, both stages, where it goes."""

    recordings: Path  # folder of *.mcap recordings, labeled with avil-label
    output: Path = Path("runs/avil")  # the run folder
    network: NetworkConfig = field(default_factory=NetworkConfig)
    conditions: ConditionFilter = field(default_factory=ConditionFilter)
    stage1_epochs: int = 200  # f1 against the masks (BCE)
    stage2_epochs: int = 200  # f2-f4 with f1 frozen (MSE)
    batch_size: int = 8
    stage1_lr: float = 1e-4  # Adam, cosine-annealed to 0 over the stage, per step
    stage2_lr: float = 1e-4
    stage2_joint_noise_rad: float = 0.02  # std of each sample's random joint offset, per joint
    stage2_correction_frames: float = 5.0  # frames over which the targets undo it (e-folding)
    stage2_slowed_fraction: float = 0.5  # share of samples whose joint history is slowed
    # Stage 2 also trains on every training episode retargeted to this many virtual bowl
    # placements, uniform over the table region below (avil_model.data.retarget); 0: none.
    stage2_retargets: int = 0
    stage2_retarget_radius_m: tuple[float, float] = (0.30, 0.66)  # from the robot base
    stage2_retarget_bearing_deg: tuple[float, float] = (5.0, 150.0)  # from +x towards +y
    # Each virtual bowl reached only from the demos whose bowl stood within this of the demo
    # bowl nearest it; None: from every demo.
    stage2_retarget_nearest_m: float | None = None
    # Stage 2 trains on at most this much of each demo's final hold above the bowl
    # (avil_model.data.final_hold); None: all of it.
    stage2_hold_kept_s: float | None = None
    validation_fraction: float = 0.2  # of the episodes, never of the frames
    verified_only: bool = False  # train stage 1 on verified labels only
    augment: bool = True  # stage 1: images zoomed about the bowl, bowl painted, recoloured
    # With `augment` (and only then), stage 1 also pastes random shapes beside the bowl
    # (`ClutterPaste`): f1 leaves props on the table dark (decision 012).
    clutter: bool = True
    seed: int = 0
    device: str = "auto"  # "auto" (cuda if present), "cpu", "cuda", "cuda:1"
    bf16: bool = False  # bfloat16 autocast for f1 (CPU with AVX-512 bf16, or GPU)
    threads: int | None = None  # torch CPU threads; None: distributed.default_threads
    checkpoint_every_steps: int = 0  # also checkpoint mid-epoch; 0: at epoch ends only
    resume: bool = False  # continue the run in `output` from its last checkpoint
    # Take f1 from this checkpoint folder (another run's, on the same episodes) and train
    # stage 2 only: a sweep over the head's settings on one attention network.
    stage1_from: Path | None = None

    def __post_init__(self) -> None:
        if self.stage1_epochs < 1 or self.stage2_epochs < 1:
            raise ValueError("epochs per stage must be >= 1")
        if self.batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {self.batch_size}")
        if self.stage2_joint_noise_rad < 0.0 or self.stage2_correction_frames <= 0.0:
            raise ValueError("stage2_joint_noise_rad must be >= 0, stage2_correction_frames > 0")
        if self.stage2_retargets < 0:
            raise ValueError(f"stage2_retargets must be >= 0, got {self.stage2_retargets}")
        if self.stage2_retarget_nearest_m is not None and self.stage2_retarget_nearest_m < 0.0:
            raise ValueError(
                f"stage2_retarget_nearest_m must be >= 0, got {self.stage2_retarget_nearest_m}"
            )
        if self.stage2_hold_kept_s is not None and self.stage2_hold_kept_s < 0.0:
            raise ValueError(f"stage2_hold_kept_s must be >= 0, got {self.stage2_hold_kept_s}")
        if not 0.0 <= self.stage2_slowed_fraction <= 1.0:
            raise ValueError("stage2_slowed_fraction must be in [0, 1]")
        if not 0.0 < self.validation_fraction < 1.0:
            raise ValueError("validation_fraction must be in (0, 1)")

    def to_dict(self) -> dict[str, Any]:
        values = dataclasses.asdict(self)
        values["recordings"] = str(self.recordings)
        values["output"] = str(self.output)
        values["stage1_from"] = None if self.stage1_from is None else str(self.stage1_from)
        return values


@dataclass(frozen=True)
class RetargetRecipe:
    """Stage 2 on the demos retargeted over the table, with the settings it needs there
    (decisions 033 and 034 in docs/decisions/): each demo carried to `placements_per_demo`
    virtual bowls, each reached from the demos nearest it, and only the start of each demo's
    final hold, where the policy would otherwise learn to stop over the bowl."""

    placements_per_demo: int = 8
    nearest_margin_m: float = 0.05
    hold_kept_s: float = 0.5

    def __post_init__(self) -> None:
        if self.placements_per_demo < 1:
            raise ValueError(f"placements_per_demo must be >= 1, got {self.placements_per_demo}")

    def applied_to(self, config: TrainConfig) -> TrainConfig:
        """`config` with this recipe's stage 2; its epochs divided by placements + 1, so
        stage 2 runs as many batches as on the recorded demos alone."""
        return dataclasses.replace(
            config,
            stage2_epochs=max(1, round(config.stage2_epochs / (self.placements_per_demo + 1))),
            stage2_retargets=self.placements_per_demo,
            stage2_retarget_nearest_m=self.nearest_margin_m,
            stage2_hold_kept_s=self.hold_kept_s,
        )
