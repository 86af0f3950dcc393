"""Stage 2's cure for the copycat stall: some samples' joint histories slowed, down to a
standstill, their targets kept.

The head reads the last k joint vectors, so it sees the joints' recent motion, and in the
demonstrations the next frame's motion is almost the last one's: a head trained on them
learns to continue whatever motion the history shows (the copycat problem of behavioural
cloning with observation histories, Wen et al. 2020). When the cup meets more resistance
than in the demonstrations (the wall of a smaller bowl, a thicker food) the arm slows, the
head continues the slower motion, and at a standstill it predicts a standstill: the spoon
sits in the bowl until the rollout's timeout.

Here a share of the samples get their history contracted towards its present joint vector
by a random factor in [0, 1) (0: standing still at the present, 1 would be the
demonstration's own motion); their targets are the demonstration's. The present is kept,
so where the cup is stays exact; what the head learns is to go on with the scoop from
where it stands, however slowly it got there. It helps where the demonstrations move, not
where they stand still themselves (hence `collector.expert.scoop` never rests between
waypoints).
"""

from __future__ import annotations

import torch


class HistorySlowdown:
    """Slows normalized joint histories (batch, k, 6) towards their last vector, a
    `fraction` of the samples each by one factor; draws from torch's global RNG (a resumed
    run repeats it), nothing when the fraction is 0."""

    def __init__(self, fraction: float) -> None:
        self.fraction = fraction
        self.enabled = fraction > 0.0  # a Python bool: no device sync per batch

    def __call__(self, history: torch.Tensor) -> torch.Tensor:
        if not self.enabled:
            return history
        batch = len(history)
        slowed = torch.rand(batch, device=history.device) < self.fraction
        factor = torch.rand(batch, device=history.device)
        keep = torch.where(slowed, factor, 1.0)[:, None, None]
        present = history[:, -1:]
        return present + (history - present) * keep
