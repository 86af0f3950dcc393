"""Wall time of the paper's full schedule (200 + 200 epochs on 1,304 labeled frames) on
this machine, and stage 1's achieved FLOP/s as a fraction of the machine's measured peak.

    .venv/bin/python bench/bench_train_schedule.py [--resolution 96x72] [--widths 16,16,16,16]
        [--threads 2] [--bf16] [--epochs 200]

Times one epoch of each stage through the real training loop (validation on a 20%
held-out set included) and projects `--epochs` per stage from it; the peak is a 2048x2048
fp32 matmul timed in the same run, the FLOPs of f1 are counted by torch's FlopCounterMode.
Benchmark on an otherwise idle machine: other load divides both figures.
"""

from __future__ import annotations

import argparse

import torch
from train_bench_setup import (
    PAPER_EPOCHS,
    PAPER_LABELED_FRAMES,
    add_network_arguments,
    network_from,
    peak_matmul_flops,
    stage1_flops_per_sample,
    time_stages,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_network_arguments(parser)
    parser.add_argument("--epochs", type=int, default=PAPER_EPOCHS, help="per stage")
    arguments = parser.parse_args()
    torch.set_num_threads(arguments.threads)
    network = network_from(arguments)
    peak_before = peak_matmul_flops()
    stage1, stage2 = time_stages(network, arguments.bf16)
    peak = max(peak_before, peak_matmul_flops())
    achieved = stage1_flops_per_sample(network) * stage1.samples_per_s
    total_s = stage1.schedule_s(arguments.epochs) + stage2.schedule_s(arguments.epochs)
    print(
        f"network: {arguments.resolution}, widths {arguments.widths}, "
        f"{'bf16' if arguments.bf16 else 'fp32'}, {arguments.threads} threads"
    )
    print(f"fp32 matmul peak: {peak / 1e9:.1f} GFLOP/s")
    print(
        f"stage 1: {stage1.samples_per_s:.0f} samples/s, {achieved / 1e9:.1f} GFLOP/s achieved, "
        f"{stage1.train_s:.2f} s/epoch + {stage1.validation_s:.2f} s validation"
    )
    print(
        f"stage 2: {stage2.samples_per_s:.0f} samples/s, {stage2.train_s:.2f} s/epoch + "
        f"{stage2.validation_s:.3f} s validation, frozen centroids {stage2.setup_s:.2f} s once"
    )
    print(
        f"full schedule {arguments.epochs}+{arguments.epochs} epochs on {PAPER_LABELED_FRAMES} "
        f"labeled frames: {total_s / 60:.1f} min projected "
        f"(stage 1 {stage1.schedule_s(arguments.epochs) / 60:.1f} min, "
        f"stage 2 {stage2.schedule_s(arguments.epochs) / 60:.1f} min); "
        f"stage-1 FLOP/s = {achieved / peak:.1%} of the measured fp32 peak"
    )


if __name__ == "__main__":
    main()
