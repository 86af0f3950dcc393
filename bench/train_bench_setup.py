"""Shared setup of the training benchmarks: the paper's data size in memory, the real stages.

Images are random (speed does not depend on their content), every frame is labeled with a
box mask, and the stages are `avil_model.training.stages`' own, timed through
`avil_model.training.loop`.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from avil_model.config import NetworkConfig, TrainConfig
from avil_model.data.episodes import Episode
from avil_model.data.samples import JointNormalization, SplitSamples, build_split
from avil_model.network.avil_network import AvilNetwork, images_to_input
from avil_model.training.distributed import Processes
from avil_model.training.loop import EpochTally, Stage, run_stage
from avil_model.training.stages import action_stage, attention_stage
from avil_model.training.train_state import Position

PAPER_LABELED_FRAMES = 1304  # "In total, we generate 1304 masks"
PAPER_EPOCHS = 200  # per stage


def add_network_arguments(parser: argparse.ArgumentParser) -> None:
    network = NetworkConfig()
    parser.add_argument(
        "--resolution", default=f"{network.image_width_px}x{network.image_height_px}"
    )
    parser.add_argument("--widths", default=",".join(map(str, network.conv_widths)))
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--bf16", action="store_true")


def network_from(arguments: argparse.Namespace) -> NetworkConfig:
    width_px, height_px = (int(v) for v in arguments.resolution.split("x"))
    widths = tuple(int(v) for v in arguments.widths.split(","))
    return NetworkConfig(image_width_px=width_px, image_height_px=height_px, conv_widths=widths)


def synthetic_episode(network: NetworkConfig, frames: int, seed: int) -> Episode:
    rng = np.random.default_rng(seed)
    height_px, width_px = network.image_height_px, network.image_width_px
    images = rng.integers(0, 256, (frames, 3, height_px, width_px), dtype=np.uint8)
    mask = np.zeros((height_px, width_px), np.uint8)
    mask[height_px // 4 : height_px // 2, width_px // 3 : width_px // 2] = 1
    box = np.array([[1 / 3, 1 / 4, 1 / 2, 1 / 2]], np.float32)
    return Episode(
        path=Path(f"synthetic{seed}.mcap"),
        scene_config={},
        images=torch.from_numpy(images),
        joints_rad=np.cumsum(rng.normal(0, 0.01, (frames, 6)), axis=0),
        masks=dict.fromkeys(range(frames), mask),
        boxes_norm=dict.fromkeys(range(frames), box),
    )


def paper_splits(
    network: NetworkConfig, train_frames: int = PAPER_LABELED_FRAMES
) -> tuple[SplitSamples, SplitSamples, JointNormalization]:
    """`train_frames` labeled training frames in episodes of ~260 frames, and a 20% held-out
    episode set, as the paper's 1,304 masks over its demonstrations."""
    per_episode = 260
    train_episodes = [
        synthetic_episode(network, min(per_episode, train_frames - start), seed)
        for seed, start in enumerate(range(0, train_frames, per_episode))
    ]
    validation_episodes = [synthetic_episode(network, train_frames // 5, 999)]
    normalization = JointNormalization.fit([e.joints_rad for e in train_episodes])
    return (
        build_split(train_episodes, network, normalization),
        build_split(validation_episodes, network, normalization),
        normalization,
    )


@dataclasses.dataclass(frozen=True)
class EpochTiming:
    samples: int
    train_s: float  # one epoch's optimizer steps
    validation_s: float  # one validation pass
    setup_s: float  # once per stage (stage 2: the frozen centroids of every frame)

    @property
    def samples_per_s(self) -> float:
        return self.samples / self.train_s

    def schedule_s(self, epochs: int) -> float:
        return self.setup_s + epochs * (self.train_s + self.validation_s)


def time_stages(
    network: NetworkConfig, bf16: bool, train_frames: int = PAPER_LABELED_FRAMES
) -> tuple[EpochTiming, EpochTiming]:
    """One epoch of stage 1 and of stage 2 through the training loop, batch 8, Adam."""
    train, validation, normalization = paper_splits(network, train_frames)
    config = TrainConfig(recordings=Path(), network=network, bf16=bf16, device="cpu")
    processes = Processes(0, 1, 1, torch.device("cpu"))
    torch.manual_seed(0)
    model = AvilNetwork(network, torch.from_numpy(normalization.step_scale))
    model = model.to(memory_format=torch.channels_last)
    stage1 = attention_stage(
        model.attention, model.attention, train, validation, config, processes.device
    )
    timing1 = _time_epoch(stage1, model.attention.parameters(), processes, 0.0)
    setup_start_s = time.perf_counter()
    stage2 = action_stage(
        model.head, model.head, model.attention, train, validation, normalization, config,
        processes.device,
    )  # fmt: skip
    setup_s = time.perf_counter() - setup_start_s
    return timing1, _time_epoch(stage2, model.head.parameters(), processes, setup_s)


def _time_epoch(
    stage: Stage, parameters: object, processes: Processes, setup_s: float
) -> EpochTiming:
    stage = dataclasses.replace(stage, epochs=1)
    optimizer = torch.optim.Adam(parameters, lr=stage.lr)  # type: ignore[arg-type]
    rows: list[dict[str, float]] = []
    start_s = time.perf_counter()
    run_stage(
        stage, optimizer, Position(stage.number, 0, 0), EpochTally(), rows, processes,
        seed=0, batch_size=8, checkpoint_every_steps=0, save=lambda position, tally: None,
    )  # fmt: skip
    total_s = time.perf_counter() - start_s
    train_s = rows[-1]["epoch_s"]
    return EpochTiming(stage.sample_count, train_s, (total_s - train_s) / 2, setup_s)


def stage1_flops_per_sample(network: NetworkConfig, batch: int = 8) -> float:
    """Forward + backward FLOPs of f1 per training sample, counted by torch."""
    model = AvilNetwork(network, torch.ones(6)).to(memory_format=torch.channels_last)
    images = images_to_input(
        torch.randint(0, 256, (batch, 3, network.image_height_px, network.image_width_px),
                      dtype=torch.uint8),
        torch.device("cpu"),
    )  # fmt: skip
    counter = FlopCounterMode(display=False)
    with counter:
        logits = model.attention(images)
        torch.nn.functional.binary_cross_entropy_with_logits(
            logits, torch.zeros_like(logits)
        ).backward()
    return counter.get_total_flops() / batch


def peak_matmul_flops(
    dtype: torch.dtype = torch.float32, size: int = 2048, repeats: int = 10
) -> float:
    """The machine's own fp32 matmul FLOP/s now, best of `repeats`."""
    a, b = torch.randn(size, size, dtype=dtype), torch.randn(size, size, dtype=dtype)
    a @ b
    best_s = float("inf")
    for _ in range(repeats):
        start_s = time.perf_counter()
        a @ b
        best_s = min(best_s, time.perf_counter() - start_s)
    return 2 * size**3 / best_s
