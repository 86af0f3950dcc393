"""The operator's scoop as key sequences: its legs, and the scoop varied per demo."""

from __future__ import annotations

from collector.expert.scoop import drag_direction, scoop_waypoints
from collector.expert.scripted_expert import ScoopRanges, sample_scoop_params
from collector.page_operator.operator import start_pose
from collector.page_operator.plan import along_heading, scoop_sequences
from collector.sim.cup_frame import cup_angles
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


def test_the_approach_stops_short_of_the_entry_point_and_the_drag_ends_at_the_experts() -> None:
    """Whole 2 cm steps past the expert's entry point (3-7 mm inside the far wall) put the
    cup into the wall; short of it, the drag makes up the difference."""
    for seed in range(12):
        scene_config = SceneConfig(position=("P1", "P2", "P3")[seed % 3], seed=seed)
        scene, pos_m, rot = start_pose(scene_config)
        params = sample_scoop_params(seed, ScoopRanges(), hold_s=2.0)
        sequences = scoop_sequences(scene, pos_m, rot, params)
        turned = along_heading(scene, cup_angles(rot).heading_rad, params)
        approach, _low, drag_end, *_ = scoop_waypoints(scene, turned)
        d = drag_direction(scene, turned)
        cup_m = pos_m.copy()
        for sequence in sequences:
            if not sequence.jog.axis.turns:
                axis = ("x", "y", "z").index(sequence.jog.axis.value)
                cup_m[axis] += sequence.jog.sign * sequence.presses * sequence.step.length_m
            if sequence.what == "over":
                entry_m = cup_m[:2].copy()
            if sequence.what == "drag":
                drag_end_m = cup_m[:2].copy()
        step_m = sequences[0].step.length_m
        # Along the drag line (towards the robot) the entry is at or inside the expert's.
        assert -1e-9 <= (entry_m - approach.pos_m[:2]) @ d < step_m
        assert abs((drag_end_m - drag_end.pos_m[:2]) @ d) <= step_m / 2 + 1e-9
