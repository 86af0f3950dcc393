"""`avil-eval --free-bowl` reaches every trial's scene, and its trials never resume from a
fixed-bowl grid's."""

from __future__ import annotations

from pathlib import Path

import pytest

import avil_model.evaluation.runner as evaluation
from avil_model.evaluation.cli import build_parser, config_from_args
from avil_model.evaluation.grid import build_grid
from avil_model.evaluation.rollout import RolloutConfig
from collector.sim.scene import Scene, build_scene
from collector.sim.scene_config import SceneConfig


def test_free_bowl_reaches_the_trial_scene(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    argv = ["--output", str(tmp_path), "--bowl", "PS", "--food", "liquid", "--position", "P2"]
    fixed = build_grid(config_from_args(build_parser().parse_args([*argv, "--trials", "1"])).grid)
    free_argv = [*argv, "--trials", "1", "--free-bowl"]
    free = build_grid(config_from_args(build_parser().parse_args(free_argv)).grid)
    assert [trial.bowl_fixed for trial in fixed + free] == [True, False]
    assert fixed[0].key != free[0].key and fixed[0].seed == free[0].seed

    built: list[Scene] = []

    def build_and_keep(config: SceneConfig) -> Scene:
        built.append(build_scene(config))
        return built[-1]

    monkeypatch.setattr(evaluation, "build_scene", build_and_keep)
    monkeypatch.setattr(evaluation, "_worker_rollout", RolloutConfig(timeout_s=0.2))
    row = evaluation.run_trial(free[0]).row
    assert row["bowl_fixed"] is False
    assert built[0].config.bowl_fixed is False and built[0].bowl_qpos_adr is not None
