"""The operator's scoop as key sequences: its legs, and the scoop varied per demo."""

from __future__ import annotations

from collector.expert.scripted_expert import ScoopRanges, sample_scoop_params
from collector.page_operator.operator import start_pose
from collector.page_operator.plan import scoop_sequences
from collector.sim.scene_config import SceneConfig


def _plan(scene_config: SceneConfig, seed: int | None) -> list[tuple[str, str, int]]:
    scene, pos_m, rot = start_pose(scene_config)
    params = None if seed is None else sample_scoop_params(seed, ScoopRanges(), hold_s=2.0)
    return [
        (sequence.what, sequence.jog.name, sequence.presses)
        for sequence in scoop_sequences(scene, pos_m, rot, params)
    ]


def test_the_default_scoop_goes_over_tilts_enters_drags_tips_and_lifts() -> None:
    legs = [what for what, _jog, _presses in _plan(SceneConfig(position="P1"), None)]
    assert legs[-5:] == ["down", "enter", "drag", "tip up", "lift"]
    assert "tilt in" in legs and legs[0] == "over"
    assert len(legs) <= 8  # the goal: at most 8 key sequences per demo


def test_a_varied_scoop_follows_its_seed() -> None:
    scene_config = SceneConfig(position="P2", seed=3)
    plans = [tuple(_plan(scene_config, seed)) for seed in range(6)]
    assert len(set(plans)) >= 3  # pitches, heights and drag line differ between demos
    assert plans[2] == tuple(_plan(scene_config, 2))  # the same seed, the same presses
    for plan in plans:
        assert [what for what, _jog, _presses in plan][-4:] == ["enter", "drag", "tip up", "lift"]
