"""Stage-1 samples/s by training resolution and f1 widths: the measurement behind the
defaults (96x72, 16-16-16-16) and the paper-schedule minutes each choice implies.

    .venv/bin/python bench/bench_train_resolution.py [--threads 2] [--batches 60]

Each setting trains `--batches` batches of 8 (f1 forward + BCE + backward + Adam, through
`avil_model.training.stages.attention_stage`) after 5 warm-up batches.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch
from train_bench_setup import PAPER_EPOCHS, PAPER_LABELED_FRAMES, paper_splits

from avil_model.config import NetworkConfig, TrainConfig
from avil_model.network.avil_network import AvilNetwork
from avil_model.training.stages import attention_stage

SETTINGS = (
    ((64, 48), (16, 16, 16, 16)),
    ((96, 72), (16, 16, 16, 16)),
    ((96, 96), (16, 16, 16, 16)),
    ((128, 96), (16, 16, 16, 16)),
    ((96, 72), (16, 32, 32, 32)),
    ((96, 72), (8, 16, 16, 16)),
)


def stage1_samples_per_s(network: NetworkConfig, batches: int) -> float:
    train, validation, normalization = paper_splits(network, train_frames=8 * (batches + 5))
    model = AvilNetwork(network, torch.from_numpy(normalization.step_scale))
    model = model.to(memory_format=torch.channels_last)
    config = TrainConfig(recordings=Path(), network=network)
    stage = attention_stage(
        model.attention, model.attention, train, validation, config, torch.device("cpu")
    )
    optimizer = torch.optim.Adam(model.attention.parameters(), lr=1e-4)
    order = torch.randperm(stage.sample_count)
    start_s = 0.0
    for step in range(batches + 5):
        if step == 5:
            start_s = time.perf_counter()
        loss = stage.batch_loss(order[step * 8 : (step + 1) * 8])
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
    return 8 * batches / (time.perf_counter() - start_s)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--batches", type=int, default=60)
    arguments = parser.parse_args()
    torch.set_num_threads(arguments.threads)
    lines = []
    for (width_px, height_px), widths in SETTINGS:
        network = NetworkConfig(
            image_width_px=width_px, image_height_px=height_px, conv_widths=widths
        )
        rate = stage1_samples_per_s(network, arguments.batches)
        minutes = PAPER_EPOCHS * PAPER_LABELED_FRAMES / rate / 60
        lines.append(
            f"{width_px}x{height_px} widths {'-'.join(map(str, widths))}: {rate:.0f} samples/s, "
            f"stage 1 of the paper schedule {minutes:.1f} min"
        )
        print(lines[-1], flush=True)
    print(f"stage-1 samples/s by setting ({arguments.threads} threads): " + "; ".join(lines))


if __name__ == "__main__":
    main()
