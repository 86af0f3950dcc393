"""Stage 2's history slowdown: a share of the samples' joint histories contracted towards
their present vector, down to a standstill; the present untouched; nothing at fraction 0."""

from __future__ import annotations

import pytest
import torch

from avil_model.data.history_slowdown import HistorySlowdown
from avil_model.training import cli


def test_a_share_of_histories_is_slowed_towards_its_present() -> None:
    torch.manual_seed(0)
    history = torch.randn(4000, 4, 6)
    slowed = HistorySlowdown(0.5)(history)

    present = history[:, -1:]
    torch.testing.assert_close(slowed[:, -1], history[:, -1])
    # Each sample's contraction factor, fitted over all its joints and frames (one element
    # alone can be near zero and make the ratio meaningless).
    offset, slowed_offset = history - present, slowed - present
    factor = (slowed_offset * offset).sum(dim=(1, 2)) / (offset**2).sum(dim=(1, 2))
    torch.testing.assert_close(
        slowed - present, (history - present) * factor[:, None, None], rtol=1e-4, atol=1e-5
    )
    unchanged = torch.isclose(factor, torch.ones(()))
    assert 0.45 < unchanged.float().mean() < 0.55
    changed = factor[~unchanged]
    assert float(changed.min()) >= 0.0 and float(changed.max()) < 1.0
    assert 0.45 < float(changed.mean()) < 0.55  # uniform in [0, 1)
    standstill = HistorySlowdown(1.0)(history)
    assert float((standstill - present).abs().max()) < float((history - present).abs().max())


def test_the_draw_follows_torch_s_rng_and_a_zero_fraction_draws_nothing() -> None:
    history = torch.randn(8, 4, 6)
    torch.manual_seed(3)
    first = HistorySlowdown(0.5)(history)
    torch.manual_seed(3)
    torch.testing.assert_close(first, HistorySlowdown(0.5)(history))

    state = torch.get_rng_state()
    assert HistorySlowdown(0.0)(history) is history
    assert torch.equal(torch.get_rng_state(), state)


def test_the_slowdown_is_on_by_default_and_set_from_the_command_line() -> None:
    assert cli.parse_config(["recordings"]).stage2_slowed_fraction == 0.5
    config = cli.parse_config(["recordings", "--stage2-slowed-fraction", "0"])
    assert config.stage2_slowed_fraction == 0.0
    with pytest.raises(SystemExit):
        cli.parse_config(["recordings", "--stage2-slowed-fraction", "1.5"])
