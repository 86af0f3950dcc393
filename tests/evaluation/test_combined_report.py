"""`avil-eval --combine`: one report with intervals over evaluation folders the runner wrote."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from matplotlib.container import ErrorbarContainer
from PIL import Image

from avil_model.evaluation.cli import main
from avil_model.evaluation.report import chart_figures

_ONE_SCENE = ["--trials", "1", "--bowl", "TG", "--food", "granular", "--position", "P1"]


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two baseline evaluations of one scene; their base seeds stand in for two trainings."""
    folders = []
    for seed in (0, 1):
        folder = tmp_path_factory.mktemp(f"seed-{seed}")
        argv = [*_ONE_SCENE, "--no-distractor-test", "--workers", "1", "--seed", str(seed)]
        assert main([*argv, "--output", str(folder)]) == 0
        folders.append(folder)
    return folders


def results(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "results.jsonl").read_text().splitlines()]


def test_one_evaluation_reports_intervals_over_its_trials_only(two_runs: list[Path]) -> None:
    report = json.loads((two_runs[0] / "report.json").read_text())
    assert report["runs"] == [two_runs[0].name]
    score = results(two_runs[0])[0]["score"]
    assert report["overall"]["means"]["baseline"] == {"mean": score, "low": score, "high": score}
    assert report["overall"]["spread"] == {"baseline": None}
    markdown = (two_runs[0] / "report.md").read_text()
    assert "over the trials of the single run" in markdown and "per run" not in markdown


def test_the_combined_report_covers_both_runs_with_intervals_and_error_bars(
    two_runs: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["--combine", *map(str, two_runs), "--output", str(tmp_path)]) == 0
    scores = [results(folder)[0]["score"] for folder in two_runs]
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["runs"] == [str(folder) for folder in two_runs]
    overall = report["overall"]
    assert overall["means"]["baseline"]["mean"] == pytest.approx(sum(scores) / 2)
    assert overall["means"]["baseline"]["low"] == pytest.approx(min(scores))
    assert overall["means"]["baseline"]["high"] == pytest.approx(max(scores))
    assert overall["spread"]["baseline"]["min"] == min(scores)
    assert overall["spread"]["baseline"]["max"] == max(scores)
    assert overall["runs"] == 2 and overall["trials"] == {"baseline": 2}
    assert overall["avil_minus_baseline"] is None
    (entry,) = report["groups"]["bowl"]
    assert entry["name"] == "TG" and entry["means"]["baseline"] == overall["means"]["baseline"]
    mean = overall["means"]["baseline"]
    expected_cell = f"{mean['mean']:.2f} [{mean['low']:.2f}, {mean['high']:.2f}]"
    markdown = (tmp_path / "report.md").read_text()
    assert f"| TG | {expected_cell} |" in markdown
    assert "resample the 2 runs" in markdown and "baseline per run" in markdown
    assert f"baseline: mean success {expected_cell}" in capsys.readouterr().out

    for figure in chart_figures(report).values():
        (axes,) = figure.axes
        assert any(isinstance(container, ErrorbarContainer) for container in axes.containers)
    for chart in ("success_per_bowl.png", "success_per_food.png", "success_per_position.png"):
        with Image.open(tmp_path / chart) as image:
            assert image.format == "PNG" and image.width > 500


def test_runs_with_different_grids_are_reported_on_the_shared_trials(
    two_runs: list[Path], tmp_path: Path
) -> None:
    wider = tmp_path / "wider"
    shutil.copytree(two_runs[1], wider)
    extra = {**results(wider)[0], "key": "baseline/TG/granular/P1/clear/1", "trial_index": 1}
    with open(wider / "results.jsonl", "a") as file:
        file.write(json.dumps(extra) + "\n")
    output = tmp_path / "combined"
    assert main(["--combine", str(two_runs[0]), str(wider), "--output", str(output)]) == 0
    report = json.loads((output / "report.json").read_text())
    assert report["trials"] == 2
    assert f"1 trials not in every run are left out ({wider} 1)" in report["grid_note"]
    assert report["grid_note"] in (output / "report.md").read_text()


@pytest.mark.parametrize(
    ("make_argv", "message"),
    [
        (lambda runs, tmp: [str(tmp / "nothing")], "nothing: no results.jsonl"),
        (lambda runs, tmp: [str(tmp / "empty")], "empty/results.jsonl: no trial results"),
        (lambda runs, tmp: [str(runs[0]), str(runs[0]) + "/"], "given twice"),
        (lambda runs, tmp: [str(runs[0]), "--output", str(runs[0])], "would overwrite"),
        (lambda runs, tmp: ["ckpt", "--combine", str(runs[0])], "ckpt: --combine reads finished"),
    ],
)
def test_bad_folders_are_one_line_errors(
    two_runs: list[Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    make_argv,
    message: str,
) -> None:
    (tmp_path / "nothing").mkdir()
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "results.jsonl").write_text("")
    argv = make_argv(two_runs, tmp_path)
    argv = argv if "--combine" in argv else ["--combine", *argv]
    argv = argv if "--output" in argv else [*argv, "--output", str(tmp_path / "out")]
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1
    assert not (tmp_path / "out").exists()
