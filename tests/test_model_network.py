"""The action head works around the present joint vector, in units of per-frame motion."""

from __future__ import annotations

import torch

from avil_model.config import NetworkConfig
from avil_model.network import ActionHead

NETWORK = NetworkConfig(image_width_px=8, image_height_px=8, history_steps=3, future_steps=2)


def test_a_head_with_a_silent_last_layer_holds_the_present_joints() -> None:
    head = ActionHead(NETWORK, torch.full((6,), 0.02))
    torch.nn.init.zeros_(head.control[-1].weight)
    torch.nn.init.zeros_(head.control[-1].bias)
    history = torch.randn(5, NETWORK.history_steps, 6)

    predicted = head(torch.rand(5, 2), history)

    assert predicted.shape == (5, NETWORK.future_steps, 6)
    torch.testing.assert_close(predicted, history[:, -1:].expand(-1, 2, -1))


def test_displacements_scale_with_the_per_frame_motion_and_the_steps_ahead() -> None:
    step_scale = torch.tensor([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
    head = ActionHead(NETWORK, step_scale)
    torch.nn.init.zeros_(head.control[-1].weight)
    torch.nn.init.ones_(head.control[-1].bias)
    history = torch.zeros(1, NETWORK.history_steps, 6)

    predicted = head(torch.rand(1, 2), history)[0]

    torch.testing.assert_close(predicted, torch.stack([step_scale, 2 * step_scale]))
