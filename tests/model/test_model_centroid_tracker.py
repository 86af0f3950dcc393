"""A tracked centroid stays on the bowl when a prop far from it outshines it, a reset
searches the whole image again, and a trained predictor given a tracker predicts as the
network does where the centroid does not jump."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from avil_model.network.avil_network import attention_centroid
from avil_model.network.centroid_tracker import CentroidTracker
from avil_model.network.predictor import load_predictor
from collector.recording.contract import DEFAULT_CAMERA_HZ
from tests.model_helpers import frame_rgb, train_at_camera_hz

HEIGHT_PX, WIDTH_PX = 12, 16
BOWL_XY = torch.tensor([(3 + 0.5) / WIDTH_PX, (4 + 0.5) / HEIGHT_PX])
PROP_XY = torch.tensor([(13 + 0.5) / WIDTH_PX, (9 + 0.5) / HEIGHT_PX])


def frame_logits(bowl: float, prop: float) -> torch.Tensor:
    """Logits (1, 1, H, W) of a map lit `bowl` on one pixel at BOWL_XY, `prop` on one at
    PROP_XY (more than 0.5 image widths away) and 0.05 elsewhere."""
    attention = torch.full((HEIGHT_PX, WIDTH_PX), 0.05)
    attention[4, 3] = bowl
    attention[9, 13] = prop
    return torch.logit(attention)[None, None]


def test_a_prop_outshining_the_half_hidden_bowl_does_not_take_the_tracked_centroid() -> None:
    tracker = CentroidTracker(tolerance=0.01, radius=0.1)
    bowl_in_view, bowl_hidden = frame_logits(0.9, 0.6), frame_logits(0.5, 0.8)

    torch.testing.assert_close(tracker(bowl_in_view)[0], BOWL_XY)
    torch.testing.assert_close(tracker(bowl_hidden)[0], BOWL_XY)
    torch.testing.assert_close(attention_centroid(bowl_hidden, 0.01)[0], PROP_XY)


def test_the_search_follows_a_bowl_moving_a_little_each_frame() -> None:
    tracker = CentroidTracker(tolerance=0.01, radius=0.1)
    tracker(frame_logits(0.9, 0.6))
    attention = torch.full((HEIGHT_PX, WIDTH_PX), 0.05)
    attention[4, 4] = 0.5  # the bowl one pixel (0.06 widths) on
    attention[9, 13] = 0.8

    centroid = tracker(torch.logit(attention)[None, None])[0]

    torch.testing.assert_close(centroid, torch.tensor([4.5 / WIDTH_PX, 4.5 / HEIGHT_PX]))


def test_a_reset_searches_the_whole_image_again() -> None:
    tracker = CentroidTracker(tolerance=0.01, radius=0.1)
    tracker(frame_logits(0.9, 0.6))
    tracker.reset()
    assert tracker.last_centroid_xy is None

    torch.testing.assert_close(tracker(frame_logits(0.5, 0.8))[0], PROP_XY)


def test_a_tracker_refuses_a_batch_of_images() -> None:
    with pytest.raises(ValueError, match="one image stream"):
        CentroidTracker(tolerance=0.3)(frame_logits(0.9, 0.6).expand(2, 1, -1, -1))


def test_a_plateau_wider_than_the_radius_is_averaged_whole() -> None:
    def bowl(last_column: int) -> torch.Tensor:
        attention = torch.full((HEIGHT_PX, WIDTH_PX), 0.05)
        attention[2:9, 1 : last_column + 1] = 0.8  # a bowl wider than the radius
        attention[5, 6] = 0.9
        return torch.logit(attention)[None, None]

    tracker = CentroidTracker(tolerance=0.3, radius=0.1)
    tracker(bowl(11))
    uncovered = bowl(15)  # the arm moved off the bowl's right side

    torch.testing.assert_close(tracker(uncovered), attention_centroid(uncovered, 0.3))
    torch.testing.assert_close(
        tracker(uncovered)[0], torch.tensor([8.5 / WIDTH_PX, 5.5 / HEIGHT_PX])
    )


def test_a_predictor_with_a_fresh_tracker_predicts_what_the_network_does(
    tmp_path: Path,
) -> None:
    predictor = load_predictor(train_at_camera_hz(tmp_path, DEFAULT_CAMERA_HZ).checkpoint)
    tracker = CentroidTracker(predictor.config.argmax_tolerance)
    rgb = frame_rgb(episode=0, frame=3)
    history_rad = np.random.default_rng(0).normal(0.0, 0.3, (4, 6))

    tracked = predictor.predict(rgb, history_rad, tracker)

    np.testing.assert_array_equal(tracked, predictor.predict(rgb, history_rad))
    np.testing.assert_allclose(
        tracker.last_centroid_xy.numpy(), predictor.attention(rgb).centroid_xy
    )
