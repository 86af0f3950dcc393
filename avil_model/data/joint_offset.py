"""Stage 2's cure for compounding error: each sample's joint history shifted at random, its
targets leading back to the demonstration.

Trained on the demonstrations' own states only, the head predicts one step well but,
running on its own output, drifts to about the same place wherever the bowl stands: from
the second frame on the joints alone tell the demonstrations apart (all start from one
pose), so the head has little use for the centroid.

Here every sample's k joint vectors get one random offset (std `joint_noise_rad` per
joint; the motion within the history is kept), and its m targets the same offset decaying
as exp(-i / correction_frames) at i frames ahead: from a state beside the demonstration,
go back to it over a few frames, as a demonstrator would. Offsets of the size of the bowl's
placement jitter (0.02 rad of shoulder pan is 1 cm at P1) make the joints ambiguous about
which demonstration this is, so the head has to read the bowl's place from the centroid.
"""

from __future__ import annotations

import torch


class JointOffset:
    """Shifts normalized joint histories (batch, k, 6) and targets (batch, m, 6) alike;
    `joint_std_rad` (6,) is the normalization's std, so the offset is in rad per joint.
    Draws from torch's global RNG (a resumed run repeats it); no draw when the std is 0."""

    def __init__(
        self,
        joint_noise_rad: float,
        correction_frames: float,
        joint_std_rad: torch.Tensor,
        future_steps: int,
    ) -> None:
        self.enabled = joint_noise_rad > 0.0  # a Python bool: no device sync per batch
        self.noise = joint_noise_rad / joint_std_rad
        steps_ahead = torch.arange(1, future_steps + 1, device=joint_std_rad.device)
        self.decay = torch.exp(-steps_ahead / correction_frames)[None, :, None]

    def __call__(
        self, history: torch.Tensor, target: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        if not self.enabled:
            return history, target
        offset = torch.randn(len(history), 1, history.shape[2], device=history.device)
        offset = offset * self.noise
        return history + offset, target + offset * self.decay
