"""Evaluation: the baseline is a real baseline, the grid resumes, the report is written."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

import avil_model.evaluation.runner as evaluation
from avil_model.evaluation.baseline import BaselinePolicy, SimBowlDetector
from avil_model.evaluation.cli import main
from avil_model.evaluation.grid import GridSpec, build_grid
from avil_model.evaluation.report import write_report
from avil_model.evaluation.rollout import run_rollout
from avil_model.evaluation.runner import EvaluationConfig, run_evaluation
from avil_model.evaluation.runs import tag_run
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from collector.station.trial import TrialResult
from tests.evaluation_helpers import TINY_BASELINE_GRID


def baseline_trial(scene_config: SceneConfig) -> TrialResult:
    scene = build_scene(scene_config)
    with SimStation(FeedingSim(scene)) as station:
        return run_rollout(station, BaselinePolicy(SimBowlDetector(station)))


def test_baseline_acquires_food_at_p1_and_is_deterministic() -> None:
    scene = SceneConfig(bowl="TG", food="granular", position="P1", seed=11)
    first = baseline_trial(scene)
    second = baseline_trial(scene)
    assert first == second
    assert first.score > 0
    assert first.in_spoon > 0
    assert first.lifted


def test_grid_is_the_papers_and_seeds_pair_the_methods() -> None:
    trials = build_grid(GridSpec())
    assert len(trials) == 2 * (4 * 3 * 3 + 3) * 5
    assert len({trial.key for trial in trials}) == len(trials)
    by_scene: dict[tuple, set[int]] = {}
    for trial in trials:
        scene = (trial.bowl, trial.food, trial.position, trial.trial_index)
        by_scene.setdefault(scene, set()).add(trial.seed)
    assert all(len(seeds) == 1 for seeds in by_scene.values())


def test_interrupted_evaluation_resumes_without_redoing_trials(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    grid = TINY_BASELINE_GRID
    config = EvaluationConfig(output=tmp_path, grid=grid, workers=1, rollout_strips=1)
    rows = run_evaluation(config)
    assert [row["trial_index"] for row in rows] == [0, 1]
    strips = sorted((tmp_path / "rollouts").glob("*.png"))
    assert [path.name for path in strips] == ["baseline_TG_granular_P1_clear_0.png"]
    strip = cv2.imread(str(strips[0]))
    assert strip.shape[0] == 22 + 18 + 240 and strip.shape[1] == 10 * 320
    assert strip[40:, :320].std() > 10 and not np.array_equal(strip[40:, :320], strip[40:, -320:])
    results = tmp_path / "results.jsonl"
    first_line = results.read_text().splitlines()[0]
    results.write_text(first_line + "\n" + '{"key": "torn')

    ran = []
    original = evaluation.run_trial
    monkeypatch.setattr(evaluation, "run_trial", lambda trial: ran.append(trial) or original(trial))
    resumed = run_evaluation(config)
    assert [trial.trial_index for trial in ran] == [1]
    assert [row["score"] for row in resumed] == [row["score"] for row in rows]
    # The torn line is cut before the resumed row is appended: every line is one whole row.
    lines = results.read_text().splitlines()
    assert [json.loads(line)["trial_index"] for line in lines] == [0, 1]

    summary = write_report(tag_run(resumed, "only"), {}, tmp_path, ["note"])
    report = json.loads((tmp_path / "report.json").read_text())
    expected = sum(row["score"] for row in rows) / 2
    assert report["overall"]["means"]["baseline"]["mean"] == pytest.approx(expected)
    assert (tmp_path / "report.md").read_text().count("| P1 |") == 1
    for chart in summary["charts"]:
        assert (tmp_path / chart).stat().st_size > 1000


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--trials", "0"], "trials must be at least 1"),
        (["--bowl", "XL"], "unknown bowl 'XL'; valid: TG, PS, PM, PL"),
        (["missing_checkpoint"], "missing_checkpoint: no such checkpoint folder"),
    ],
)
def test_bad_input_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    exit_code = main([*argv, "--output", str(tmp_path / "out")])
    error = capsys.readouterr().err
    assert exit_code == 2
    assert message in error
    assert error.count("\n") == 1
