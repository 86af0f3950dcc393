"""Policy inference latency per control step at the training resolution: one camera frame
(resized like the training frames) and the joint history in, the next m joint vectors out.

    .venv/bin/python bench/bench_train_inference.py [--resolution 96x72] [--widths 16,16,16,16]
        [--steps 500]

Times `AvilPredictor.predict` (resize, f1, centroid, f2-f4, denormalization) with 1 and 2 torch
threads on a 320x240 frame; weights do not change the speed, so the network is untrained.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from train_bench_setup import add_network_arguments, network_from

from avil_model.data.samples import JointNormalization
from avil_model.data.training_camera import TrainingCamera
from avil_model.network.avil_network import AvilNetwork
from avil_model.network.predictor import AvilPredictor
from collector.recording.contract import DEFAULT_CAMERA_HZ, DEFAULT_CONTROL_HZ
from collector.sim.camera import intrinsics_from_config
from collector.sim.scene_config import CameraConfig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_network_arguments(parser)
    parser.add_argument("--steps", type=int, default=500)
    arguments = parser.parse_args()
    normalization = JointNormalization(np.zeros(6), np.ones(6), np.full(6, 0.01))
    network = AvilNetwork(network_from(arguments), torch.from_numpy(normalization.step_scale))
    network = network.to(memory_format=torch.channels_last)
    camera = TrainingCamera(
        DEFAULT_CAMERA_HZ, DEFAULT_CONTROL_HZ, intrinsics_from_config(CameraConfig())
    )
    policy = AvilPredictor(network, normalization, camera, torch.device("cpu"))
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    history_rad = rng.normal(0, 1, (4, 6))
    medians_ms = {}
    for threads in (2, 1):
        torch.set_num_threads(threads)
        for _ in range(20):
            policy.predict(rgb, history_rad)
        latencies_ms = []
        for _ in range(arguments.steps):
            start_s = time.perf_counter()
            policy.predict(rgb, history_rad)
            latencies_ms.append((time.perf_counter() - start_s) * 1e3)
        medians_ms[threads] = float(np.median(latencies_ms))
        print(
            f"{threads} thread(s): median {medians_ms[threads]:.2f} ms, "
            f"p95 {np.percentile(latencies_ms, 95):.2f} ms per step"
        )
    best = min(medians_ms, key=medians_ms.__getitem__)
    print(
        f"inference at {arguments.resolution}, widths {arguments.widths}: "
        f"{medians_ms[best]:.2f} ms per step (median, {best} thread(s), batch 1)"
    )


if __name__ == "__main__":
    main()
