"""Stage 2's joint offset: one random shift per sample, over its whole history, undone
along its targets; none at all when its std is 0."""

from __future__ import annotations

import math

import pytest
import torch

from avil_model.data.joint_offset import JointOffset
from avil_model.training import cli

JOINT_STD_RAD = torch.tensor([0.8, 0.25, 0.2, 0.5, 0.1, 0.2])


def test_each_sample_is_shifted_as_one_and_its_targets_lead_back() -> None:
    offset = JointOffset(0.02, correction_frames=5.0, joint_std_rad=JOINT_STD_RAD, future_steps=3)
    history, target = torch.randn(4000, 4, 6), torch.randn(4000, 3, 6)

    torch.manual_seed(0)
    shifted_history, shifted_target = offset(history, target)

    shift = shifted_history - history
    torch.testing.assert_close(shift, shift[:, :1].expand_as(shift))
    decay = torch.tensor([math.exp(-i / 5.0) for i in (1, 2, 3)])[None, :, None]
    torch.testing.assert_close(shifted_target - target, shift[:, :1] * decay)
    shift_rad = shift[:, 0] * JOINT_STD_RAD
    torch.testing.assert_close(shift_rad.std(dim=0), torch.full((6,), 0.02), rtol=0.05, atol=0)


def test_the_draw_follows_torch_s_rng_and_a_zero_std_draws_nothing() -> None:
    offset = JointOffset(0.02, 5.0, JOINT_STD_RAD, future_steps=2)
    history, target = torch.zeros(8, 4, 6), torch.zeros(8, 2, 6)
    torch.manual_seed(3)
    first = offset(history, target)
    torch.manual_seed(3)
    second = offset(history, target)
    torch.testing.assert_close(first, second)

    state = torch.get_rng_state()
    unshifted = JointOffset(0.0, 5.0, JOINT_STD_RAD, future_steps=2)(history, target)
    assert unshifted[0] is history and unshifted[1] is target
    assert torch.equal(torch.get_rng_state(), state)


def test_the_offset_is_on_by_default_and_set_from_the_command_line() -> None:
    assert cli.parse_config(["recordings"]).stage2_joint_noise_rad == 0.02
    config = cli.parse_config(
        ["recordings", "--stage2-joint-noise-rad", "0", "--stage2-correction-frames", "8"]
    )
    assert (config.stage2_joint_noise_rad, config.stage2_correction_frames) == (0.0, 8.0)
    with pytest.raises(SystemExit):
        cli.parse_config(["recordings", "--stage2-joint-noise-rad", "-0.1"])
