"""The epoch loop both stages share: shuffled batches, cosine learning rate, Adam steps,
a progress bar, a non-finite-loss stop, per-epoch validation and checkpoints."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import torch
from tqdm import tqdm

from avil_model.errors import TrainingInputError
from avil_model.training.distributed import Processes, barrier, mean_across
from avil_model.training.train_state import Position, epoch_order


@dataclass
class EpochTally:
    """The running train loss of the epoch in progress (saved with mid-epoch checkpoints)."""

    loss_sum: float = 0.0
    batches: int = 0
    elapsed_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Stage:
    """What a stage trains and how it is judged."""

    number: int  # 1: attention f1 against masks, 2: action head f2-f4
    title: str  # the progress bar's label
    epochs: int
    lr: float  # peak learning rate, annealed by a cosine to 0 over the stage's steps
    sample_count: int  # training samples per epoch, over all processes
    batch_loss: Callable[[torch.Tensor], torch.Tensor]  # sample indices -> mean loss
    validate: Callable[[], dict[str, float]]  # validation metrics (process 0 only)


class NonFiniteLoss(RuntimeError):
    def __init__(self, position: Position, loss: float) -> None:
        super().__init__(f"stage {position.stage} epoch {position.epoch + 1} step {position.step}")
        self.position, self.loss = position, loss


SaveCheckpoint = Callable[[Position, EpochTally], None]


def run_stage(
    stage: Stage,
    optimizer: torch.optim.Optimizer,
    start: Position,
    tally: EpochTally,
    rows: list[dict[str, Any]],
    processes: Processes,
    *,
    seed: int,
    batch_size: int,
    checkpoint_every_steps: int,
    save: SaveCheckpoint,
) -> None:
    """Train `stage` from `start` to its last epoch; append one row per epoch to `rows`
    (process 0) and checkpoint through `save` after every epoch."""
    per_process = stage.sample_count // processes.world_size
    if per_process == 0:
        raise TrainingInputError(
            f"stage {stage.number} has {stage.sample_count} training samples, fewer than the "
            f"{processes.world_size} processes; record longer episodes or use fewer processes"
        )
    steps_per_epoch = math.ceil(per_process / batch_size)
    total_steps = stage.epochs * steps_per_epoch
    if start.epoch == 0 and start.step == 0 and processes.is_main:
        rows.append({"stage": stage.number, "epoch": 0, **stage.validate()})
    progress = tqdm(
        total=total_steps,
        initial=start.epoch * steps_per_epoch + start.step,
        desc=stage.title,
        unit="batch",
        disable=not processes.is_main,
        dynamic_ncols=True,
    )
    for epoch in range(start.epoch, stage.epochs):
        order = epoch_order(seed, stage.number, epoch, stage.sample_count)
        order = order[processes.rank :: processes.world_size][:per_process]
        first_step = start.step if epoch == start.epoch else 0
        if epoch != start.epoch:
            tally = EpochTally()
        started_s = time.perf_counter() - tally.elapsed_s
        for step in range(first_step, steps_per_epoch):
            lr = (
                0.5
                * stage.lr
                * (1 + math.cos(math.pi * (epoch * steps_per_epoch + step) / total_steps))
            )
            for group in optimizer.param_groups:
                group["lr"] = lr
            loss = stage.batch_loss(order[step * batch_size : (step + 1) * batch_size])
            loss_value = float(mean_across(loss, processes))
            if not math.isfinite(loss_value):
                progress.close()
                raise NonFiniteLoss(Position(stage.number, epoch, step), loss_value)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            tally.loss_sum += loss_value
            tally.batches += 1
            progress.update()
            progress.set_postfix(loss=f"{loss_value:.4g}", epoch=epoch + 1, refresh=False)
            done = step + 1
            if (
                checkpoint_every_steps
                and done % checkpoint_every_steps == 0
                and done < steps_per_epoch
            ):
                tally.elapsed_s = time.perf_counter() - started_s
                save(Position(stage.number, epoch, done), tally)
        if processes.is_main:
            rows.append(
                {
                    "stage": stage.number,
                    "epoch": epoch + 1,
                    "train_loss": tally.loss_sum / max(1, tally.batches),
                    "lr": lr,
                    "epoch_s": time.perf_counter() - started_s,
                    **stage.validate(),
                }
            )
        save(Position(stage.number, epoch + 1, 0), EpochTally())
        barrier(processes)
    progress.close()
