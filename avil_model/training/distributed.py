"""One process or several under `torchrun`: DDP with gloo on CPU and nccl on GPU.

    torchrun --standalone --nproc_per_node 2 -m avil_model.training.cli recordings/

Each process trains on its share of every epoch's order; gradients are averaged by DDP,
losses by `mean_across`. Process 0 alone validates and writes the run folder.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch
import torch.distributed as dist

from avil_model.errors import TrainingInputError


@dataclass(frozen=True)
class Processes:
    """This process's place among the training processes."""

    rank: int
    world_size: int
    local_world_size: int
    device: torch.device

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    @property
    def distributed(self) -> bool:
        return self.world_size > 1


def start_processes(device_option: str, threads: int | None) -> Processes:
    """Join the torchrun group when there is one; pick the device and CPU threads."""
    world_size = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    local_world_size = int(os.environ.get("LOCAL_WORLD_SIZE", str(world_size)))
    device = _device(device_option, local_rank)
    if device.type == "cpu":
        torch.set_num_threads(threads or default_threads(local_world_size))
    if world_size > 1 and not dist.is_initialized():
        dist.init_process_group(backend="nccl" if device.type == "cuda" else "gloo")
    return Processes(rank, world_size, local_world_size, device)


def default_threads(local_world_size: int) -> int:
    """CPU threads per process: the cores shared by the local processes, but 1 when the
    machine is already busy (1-minute load average at least half the cores), where OpenMP
    threads waiting on each other made 2-thread training ~10x slower than 1 thread."""
    cores = os.cpu_count() or 1
    if os.getloadavg()[0] >= cores / 2:
        return 1
    return max(1, cores // local_world_size)


def mean_across(value: torch.Tensor, processes: Processes) -> torch.Tensor:
    """The mean of a scalar over all processes (itself with one process)."""
    if not processes.distributed:
        return value.detach()
    total = value.detach().clone()
    dist.all_reduce(total, op=dist.ReduceOp.SUM)
    return total / processes.world_size


def barrier(processes: Processes) -> None:
    if processes.distributed:
        dist.barrier()


def stop_processes(processes: Processes) -> None:
    if processes.distributed and dist.is_initialized():
        dist.destroy_process_group()


def _device(option: str, local_rank: int) -> torch.device:
    if option == "auto":
        option = "cuda" if torch.cuda.is_available() else "cpu"
    if option.startswith("cuda"):
        if not torch.cuda.is_available():
            raise TrainingInputError(f"--device {option}: no CUDA GPU here; use --device cpu")
        return torch.device(option if ":" in option else f"cuda:{local_rank}")
    if option != "cpu":
        raise TrainingInputError(f"--device {option}: expected auto, cpu, cuda or cuda:N")
    return torch.device("cpu")
