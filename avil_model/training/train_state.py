"""What a resumed run needs besides the weights: where it was, the optimizer, the RNGs.

The sampler needs no saved state of its own: each epoch's order is a permutation drawn from
a generator seeded by (seed, stage, epoch), so the position (stage, epoch, step) says which
batch comes next.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch


@dataclass(frozen=True)
class Position:
    """The next batch to train: stage 1 or 2, epoch from 0, step within the epoch."""

    stage: int
    epoch: int
    step: int

    def to_dict(self) -> dict[str, int]:
        return asdict(self)


def epoch_order(seed: int, stage: int, epoch: int, sample_count: int) -> torch.Tensor:
    """The shuffled sample order of one epoch, the same in every process and every run."""
    generator = torch.Generator().manual_seed(seed * 1_000_003 + stage * 10_007 + epoch)
    return torch.randperm(sample_count, generator=generator)


def optimizer_tensors(optimizer: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], Any]:
    """Optimizer state as flat named tensors plus its JSON-ready param groups."""
    state = optimizer.state_dict()
    tensors = {
        f"optimizer.{index}.{key}": value.detach().cpu()
        for index, values in state["state"].items()
        for key, value in values.items()
    }
    return tensors, state["param_groups"]


def load_optimizer(
    optimizer: torch.optim.Optimizer, tensors: dict[str, torch.Tensor], param_groups: Any
) -> None:
    per_parameter: dict[int, dict[str, torch.Tensor]] = {}
    for name, value in tensors.items():
        if name.startswith("optimizer."):
            _, index, key = name.split(".", 2)
            per_parameter.setdefault(int(index), {})[key] = value
    optimizer.load_state_dict({"state": per_parameter, "param_groups": param_groups})


def rng_tensors() -> dict[str, torch.Tensor]:
    tensors = {"rng.torch_cpu": torch.get_rng_state()}
    if torch.cuda.is_available():
        tensors["rng.torch_cuda"] = torch.cuda.get_rng_state()
    return tensors


def restore_rng(tensors: dict[str, torch.Tensor]) -> None:
    torch.set_rng_state(tensors["rng.torch_cpu"])
    if "rng.torch_cuda" in tensors and torch.cuda.is_available():
        torch.cuda.set_rng_state(tensors["rng.torch_cuda"])
