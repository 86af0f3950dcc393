"""Training throughput: stage-1 (f1 vs masks) and stage-2 (f2-f4, frozen f1) samples/s.

    .venv/bin/python bench/bench_train_throughput.py [--resolution 96x72] [--widths 16,16,16,16]
        [--threads 2] [--bf16] [--frames 1304]

Runs one epoch of each stage through `avil_model.training.loop.run_stage` (batch 8, Adam, the
cosine schedule) on `--frames` labeled training frames in memory; the images are random,
since speed does not depend on their content. Benchmark on an otherwise idle machine.
"""

from __future__ import annotations

import argparse

import torch
from train_bench_setup import (
    PAPER_LABELED_FRAMES,
    add_network_arguments,
    network_from,
    time_stages,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_network_arguments(parser)
    parser.add_argument("--frames", type=int, default=PAPER_LABELED_FRAMES)
    arguments = parser.parse_args()
    torch.set_num_threads(arguments.threads)
    network = network_from(arguments)
    stage1, stage2 = time_stages(network, arguments.bf16, arguments.frames)
    print(
        f"network: {arguments.resolution}, widths {arguments.widths}, "
        f"{'bf16' if arguments.bf16 else 'fp32'}, {arguments.threads} threads, "
        f"{arguments.frames} training frames"
    )
    print(f"stage 1 epoch: {stage1.train_s:.2f} s, validation {stage1.validation_s:.2f} s")
    print(
        f"stage 2 epoch: {stage2.train_s:.2f} s, validation {stage2.validation_s:.3f} s, "
        f"frozen centroids {stage2.setup_s:.2f} s"
    )
    print(
        f"training throughput: stage 1 {stage1.samples_per_s:.0f} samples/s, "
        f"stage 2 {stage2.samples_per_s:.0f} samples/s"
    )


if __name__ == "__main__":
    main()
