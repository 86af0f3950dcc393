"""Sweeps over several trainings: each run classed against its own training placements,
means over the runs with intervals, the lowest point, and the charts."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import pytest

from avil_model.evaluation.cli import EXIT_BAD_INPUT, main
from avil_model.evaluation.runner import RESULTS_FILE
from avil_model.evaluation.sweep_report import (
    BOWL_SIZE_PNG,
    DISTANCE_CURVE_PNG,
    SWEEP_MD,
    heat_map_png,
    write_sweep_report,
)
from avil_model.evaluation.sweep_runs import combine_sweeps
from avil_model.evaluation.sweeps import SweepTarget, bowl_size_sweep, parse_diameters
from collector.recording import contract
from collector.sim.conditions import PAPER_CONDITIONS

POINTS = {"near": (0.0, 0.50), "gap": (0.20, 0.50)}
CONDITIONS = PAPER_CONDITIONS.with_positions(POINTS)


def _sweep_folder(
    folder: Path, sweep: str, scores: dict[str, dict[str, list[float]]], trained: dict
) -> Path:
    """A sweep folder as avil-eval writes it: results.jsonl rows, then sweep.json."""
    key_field = contract.SCENE_KEY_POSITION if sweep == "positions" else contract.SCENE_KEY_BOWL
    rows = []
    for name, by_method in scores.items():
        for method, trial_scores in by_method.items():
            for trial_index, score in enumerate(trial_scores):
                scene = {"bowl": "TG", "food": "granular", "position": "P1", key_field: name}
                rows.append(
                    {
                        "key": f"{method}/{name}/{trial_index}",
                        "method": method,
                        **scene,
                        "distractors": False,
                        "trial_index": trial_index,
                        "seed": 100 + trial_index,
                        "score": score,
                    }
                )
    folder.mkdir(parents=True)
    (folder / RESULTS_FILE).write_text("".join(json.dumps(row) + "\n" for row in rows))
    conditions = CONDITIONS
    if sweep == "bowl-size":
        conditions = bowl_size_sweep(parse_diameters("0.12:0.15:0.03"), SweepTarget()).conditions
    write_sweep_report(sweep, rows, conditions, trained, folder)
    return folder


def _placed(*xy_m: tuple[float, float]) -> dict:
    return {contract.SCENE_KEY_PLACED_BOWL_XY: [list(xy) for xy in xy_m]}


def test_each_run_is_classed_against_its_own_training_placements(tmp_path: Path) -> None:
    # Run a trained beside "near" only: "gap", 20 cm away, is beyond its region. Run b
    # trained beside both points: both are inside its region.
    run_a = _sweep_folder(
        tmp_path / "a",
        "positions",
        {"near": {"avil": [1.0, 1.0], "baseline": [0.7, 0.7]}, "gap": {"avil": [0.0, 0.0]}},
        _placed((0.0, 0.51)),
    )
    run_b = _sweep_folder(
        tmp_path / "b",
        "positions",
        {
            "near": {"avil": [1.0, 0.0], "baseline": [0.7, 0.7]},
            "gap": {"avil": [0.7, 0.7], "baseline": [1.0, 1.0]},
        },
        _placed((0.0, 0.52), (0.21, 0.50)),
    )
    summary = combine_sweeps({"a": run_a, "b": run_b}, tmp_path / "combined")

    inside = summary["goal"]["inside"]
    # a: near 1.0; b: (0.5 + 0.7) / 2 = 0.6 -> mean of the run means 0.8
    assert inside["means"]["avil"]["mean"] == pytest.approx(0.8)
    assert inside["means"]["avil"]["low"] <= 0.8 <= inside["means"]["avil"]["high"]
    assert inside["lowest"]["avil"] == pytest.approx(0.5)  # b's "near"
    assert inside["points"] == 3 and inside["runs"] == 2
    # paired by scene where both methods ran: a near +0.3, +0.3; b near +0.3, −0.7, gap −0.3, −0.3
    expected = (0.3 + (0.3 - 0.7 - 0.3 - 0.3) / 4) / 2
    assert inside["avil_minus_baseline"]["mean"] == pytest.approx(expected)
    assert summary["goal"]["band"] is None
    by_distance = summary["success_by_distance"]
    assert by_distance[">20 cm"]["means"]["avil"]["mean"] == 0.0  # a's "gap" only
    assert by_distance["0–2 cm"]["runs"] == 2

    markdown = (tmp_path / "combined" / SWEEP_MD).read_text()
    assert "Runs: a, b; 14 trials." in markdown
    assert "| inside | 3 | 0.80 [" in markdown and "avil 0.50, baseline 0.70 |" in markdown
    for png in (heat_map_png("avil"), heat_map_png("baseline"), DISTANCE_CURVE_PNG):
        image = cv2.imread(str(tmp_path / "combined" / png))
        assert image is not None and image.shape[0] > 300 and image.std() > 20


def test_bowl_size_sweeps_combine_per_size(tmp_path: Path) -> None:
    runs = {
        name: _sweep_folder(
            tmp_path / name,
            "bowl-size",
            {"D0.12": {"avil": [score]}, "D0.15": {"avil": [1.0]}},
            {"bowl": ["TG"]},
        )
        for name, score in (("a", 0.0), ("b", 0.7))
    }
    summary = combine_sweeps(runs, tmp_path / "combined")
    assert list(summary["sizes"]) == ["D0.12", "D0.15"]
    assert summary["sizes"]["D0.12"]["means"]["avil"]["mean"] == pytest.approx(0.35)
    assert summary["sizes"]["D0.12"]["spread"]["avil"]["min"] == 0.0
    markdown = (tmp_path / "combined" / SWEEP_MD).read_text()
    assert "| D0.12 | 12 | 0.35 [0.00, 0.70] | – |" in markdown
    assert cv2.imread(str(tmp_path / "combined" / BOWL_SIZE_PNG)).shape[0] > 300


def test_sweeps_of_different_kinds_or_no_sweep_are_refused(tmp_path: Path) -> None:
    positions = _sweep_folder(
        tmp_path / "p", "positions", {"near": {"avil": [1.0]}}, _placed((0.0, 0.5))
    )
    sizes = _sweep_folder(tmp_path / "s", "bowl-size", {"D0.12": {"avil": [1.0]}}, {})
    with pytest.raises(ValueError, match="different kinds"):
        combine_sweeps({"p": positions, "s": sizes}, tmp_path / "out")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match=r"empty: no sweep.json"):
        combine_sweeps({"p": positions, "e": tmp_path / "empty"}, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_avil_eval_combine_takes_sweep_folders(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folders = [
        _sweep_folder(
            tmp_path / name, "positions", {"near": {"avil": [1.0], "baseline": [0.7]}}, placed
        )
        for name, placed in (("a", _placed((0.0, 0.5))), ("b", _placed((0.01, 0.5))))
    ]
    output = tmp_path / "combined"
    assert main(["--combine", *map(str, folders), "--output", str(output)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == str(output / SWEEP_MD)
    assert "avil inside: mean success 1.00 [1.00, 1.00]" in lines
    assert "baseline band: mean success –" in lines

    grid_folder = tmp_path / "grid"
    grid_folder.mkdir()
    (grid_folder / RESULTS_FILE).write_text("")
    arguments = ["--combine", str(folders[0]), str(grid_folder), "--output", str(tmp_path / "x")]
    assert main(arguments) == EXIT_BAD_INPUT
    assert "sweep folders or grid folders, not both" in capsys.readouterr().err
