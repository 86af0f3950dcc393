"""The centroid is the mean of the argmax plateau; the action head works around the present
joint vector, in units of per-frame motion."""

from __future__ import annotations

import torch

from avil_model.config import NetworkConfig
from avil_model.network.avil_network import ActionHead, attention_centroid

NETWORK = NetworkConfig(image_width_px=8, image_height_px=8, history_steps=3, future_steps=2)


def probability_logits(map_: torch.Tensor) -> torch.Tensor:
    """Logits (1, 1, H, W) whose sigmoid is `map_` (H, W)."""
    return torch.logit(map_)[None, None]


def test_the_centroid_averages_the_plateau_joined_to_the_peak_and_not_a_near_rival() -> None:
    attention = torch.full((6, 10), 0.05)
    attention[1:3, 1:4] = 0.8  # the bowl: columns 1-3, rows 1-2
    attention[2, 2] = 0.9  # its peak
    attention[3, 4] = 0.7  # a diagonal neighbour still counts: 8-connected
    attention[4:6, 7:10] = 0.85  # a distractor within the tolerance, not touching the bowl

    centroid = attention_centroid(probability_logits(attention), tolerance=0.3)[0]

    xs = torch.tensor([1, 2, 3, 1, 2, 3, 4]) + 0.5
    ys = torch.tensor([1, 1, 1, 2, 2, 2, 3]) + 0.5
    torch.testing.assert_close(centroid, torch.stack([xs.mean() / 10, ys.mean() / 6]))


def test_a_tight_tolerance_keeps_only_the_peak() -> None:
    attention = torch.full((4, 4), 0.1)
    attention[1, 2], attention[1, 1] = 0.9, 0.85

    centroids = attention_centroid(probability_logits(attention).expand(3, 1, 4, 4), 0.01)

    torch.testing.assert_close(centroids, torch.tensor([[2.5 / 4, 1.5 / 4]]).expand(3, 2))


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


def test_the_head_sees_the_centroid_standardized_by_the_training_centroids() -> None:
    head = ActionHead(NETWORK, torch.full((6,), 0.02))
    centroids = torch.tensor([[0.55, 0.66], [0.57, 0.68], [0.59, 0.64]])
    history = torch.randn(3, NETWORK.history_steps, 6)
    before = head(centroids, history)

    head.fit_centroid_scale(centroids)

    torch.testing.assert_close(head.centroid_mean, torch.tensor([0.57, 0.66]))
    torch.testing.assert_close(head.centroid_std, torch.tensor([0.02, 0.02]))
    unscaled = ActionHead(NETWORK, torch.full((6,), 0.02))
    unscaled.load_state_dict(head.state_dict())
    unscaled.centroid_mean.zero_()
    unscaled.centroid_std.fill_(1.0)
    standardized = (centroids - torch.tensor([0.57, 0.66])) / 0.02
    torch.testing.assert_close(head(centroids, history), unscaled(standardized, history))
    assert not torch.allclose(head(centroids, history), before)
    assert {"centroid_mean", "centroid_std"} <= set(head.state_dict())
