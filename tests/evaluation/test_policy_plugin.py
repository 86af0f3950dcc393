"""`avil-eval --policy package.module:factory`: a policy of one's own, written against the
Gymnasium environment only (replay the nearest demonstration), evaluated beside AVIL and
the baseline into one report; bad import paths and factories are one-line errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import collector.env
from avil_model.evaluation.cli import main
from avil_model.evaluation.grid import GridSpec
from avil_model.evaluation.nearest_demo_policy import NearestDemoPolicy
from avil_model.evaluation.report import chart_figures
from avil_model.evaluation.runner import RESULTS_FILE, EvaluationConfig, run_evaluation
from collector.expert.scripted_expert import ExpertConfig, record_expert_episode
from collector.recording.contract import DEFAULT_CAMERA_HZ
from collector.sim.scene_config import SceneConfig
from tests.evaluation_helpers import SCENE_CAMERA, trained_on
from tests.model_helpers import train_at_camera_hz

NEAREST_DEMO = "avil_model.evaluation.nearest_demo_policy:make_policy"
ONE_SCENE = [
    "--trials", "1", "--workers", "1", "--no-distractor-test", "--timeout-s", "1",
    "--bowl", "TG", "--food", "granular", "--position", "P1",
]  # fmt: skip


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two scripted-expert demonstrations of TG granular food, the bowl at P1 and at P3."""
    folder = tmp_path_factory.mktemp("demos")
    short = ExpertConfig(still_s=0.2, hold_s=0.5)
    for position, seed in (("P1", 3), ("P3", 4)):
        config = SceneConfig(position=position, seed=seed)
        record_expert_episode(config, folder, f"expert_{position}", short)
    return folder


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny AVIL checkpoint that says it was trained through the evaluation's camera."""
    root = tmp_path_factory.mktemp("avil")
    trained = train_at_camera_hz(root, DEFAULT_CAMERA_HZ).checkpoint
    return trained_on(trained, root / "checkpoint", SCENE_CAMERA)


def test_the_nearest_demo_policy_replays_the_demo_of_the_bowls_place(demos: Path) -> None:
    env = gymnasium.make(collector.env.SCOOP_ENV_ID, position="P3")
    policy = NearestDemoPolicy.from_folder(demos, env.action_space)
    observation, _ = env.reset(seed=0)
    policy.reset()
    actions = []
    for _ in range(3):
        actions.append(policy.act(observation))
        observation, *_ = env.step(actions[-1])
    assert policy.chosen is not None and policy.chosen.path.name == "expert_P3.mcap"
    np.testing.assert_array_equal(actions, policy.chosen.joint_positions_rad[1:4])
    assert all(env.action_space.contains(action) for action in actions)
    env.close()


def test_avil_eval_reports_a_third_method_given_by_import_path(
    demos: Path, checkpoint: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    output = tmp_path / "eval"
    methods = ["--method", "avil", "--method", "baseline", "--policy", NEAREST_DEMO]
    argv = [str(checkpoint), "--output", str(output), *ONE_SCENE, *methods]
    assert main([*argv, "--policy-option", f"recordings={demos}"]) == 0
    rows = [json.loads(line) for line in (output / RESULTS_FILE).read_text().splitlines()]
    assert sorted(row["method"] for row in rows) == ["avil", "baseline", "nearest-demo"]
    (replayed,) = [row for row in rows if row["method"] == "nearest-demo"]
    assert replayed["key"] == "nearest-demo/TG/granular/P1/clear/0"
    assert replayed["duration_s"] == pytest.approx(1.0)
    assert "nearest-demo: mean success" in capsys.readouterr().out

    combined = tmp_path / "combined"
    shutil.copytree(output, tmp_path / "again")
    assert main(["--combine", str(output), str(tmp_path / "again"), "--output", str(combined)]) == 0
    for folder, runs in ((output, 1), (combined, 2)):
        report = json.loads((folder / "report.json").read_text())
        assert report["methods"] == ["avil", "baseline", "nearest-demo"]
        assert report["overall"]["trials"] == {"avil": runs, "baseline": runs, "nearest-demo": runs}
        (bowl,) = report["groups"]["bowl"]
        assert bowl["means"]["nearest-demo"]["mean"] == replayed["score"]
        assert "| avil | baseline | nearest-demo |" in (folder / "report.md").read_text()
        for figure in chart_figures(report).values():
            labels = figure.axes[0].get_legend_handles_labels()[1]
            assert [label for label in labels if "nearest-demo" in label]


@pytest.mark.parametrize(
    ("policy", "options", "message"),
    [
        ("nearest_demo", [], "--policy 'nearest_demo': give it as package.module:factory"),
        ("no_such_module:make", [], "cannot import no_such_module: No module named"),
        (NEAREST_DEMO + "s", [], "nearest_demo_policy has no make_policys"),
        (
            "avil_model.evaluation.nearest_demo_policy:THUMBNAIL_PX",
            [],
            "THUMBNAIL_PX is a tuple",
        ),
        (
            "collections:OrderedDict",
            [],
            "returned a OrderedDict, not a policy: it lacks needs_camera, start, act",
        ),
        (NEAREST_DEMO, ["folder=x"], "refuses the options: missing a required argument"),
        (NEAREST_DEMO, ["recordings"], "--policy-option 'recordings': give it as KEY=VALUE"),
        (NEAREST_DEMO, ["recordings={empty}"], "empty: no readable recordings to replay"),
    ],
)
def test_bad_policies_are_one_line_errors_before_any_trial(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    policy: str,
    options: list[str],
    message: str,
) -> None:
    (tmp_path / "empty").mkdir()
    argv = [*ONE_SCENE, "--output", str(tmp_path / "out"), "--policy", policy]
    for option in options:
        argv += ["--policy-option", option.format(empty=tmp_path / "empty")]
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_a_method_without_its_policy_is_refused(tmp_path: Path) -> None:
    config = EvaluationConfig(output=tmp_path, grid=GridSpec(methods=("baseline", "mine")))
    with pytest.raises(ValueError, match=r"unknown method 'mine'; valid: avil, baseline$"):
        run_evaluation(config)
    assert not (tmp_path / RESULTS_FILE).exists()
