"""Generalisation sweeps: their grids, a real positions sweep's report, the distance to the
training placements, and `avil-eval --conditions`."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from avil_model.evaluation.cli import build_parser, config_from_args, main
from avil_model.evaluation.grid import build_grid
from avil_model.evaluation.runner import EvaluationConfig
from avil_model.evaluation.sweep_report import (
    BOWL_SIZE_PNG,
    DISTANCE_CURVE_PNG,
    SWEEP_JSON,
    SWEEP_MD,
    distance_bin,
    heat_map_png,
    hull_distances_m,
    nearest_training_m,
    outside_training_region_m,
    summarize_positions,
    write_sweep_report,
)
from avil_model.evaluation.sweeps import (
    SweepTarget,
    bowl_size_sweep,
    parse_diameters,
    position_name,
    positions_sweep,
)
from collector.recording import contract
from collector.sim.conditions import PAPER_CONDITIONS
from collector.sim.scene import build_scene
from collector.sim.table_region import TableRegion, check_reachable
from tests.conditions_helpers import EXAMPLE_CONDITIONS_FILE

BASELINE = SweepTarget(methods=("baseline",))


def test_a_positions_sweep_covers_the_reachable_table_with_named_points() -> None:
    grid = positions_sweep(0.10, BASELINE)
    points = {name: grid.conditions.position_m(name) for name in grid.positions}
    assert len(points) == len(grid.positions) > 40
    for name, xy_m in points.items():
        check_reachable(xy_m, name)
        assert name == position_name(xy_m)
    assert points["x+0.00_y+0.50"] == (0.0, 0.5)  # the grid runs through P1
    assert points["x-0.30_y+0.40"] == (-0.3, 0.4)
    beyond = ~TableRegion().contains(np.array(list(points.values())))
    assert beyond.sum() > 10  # the sweep reaches past the default demo region
    trials = build_grid(grid)
    assert len(trials) == len(points) * grid.trials
    assert {(t.bowl, t.food, t.distractors) for t in trials} == {("TG", "granular", False)}
    assert len({trial.key for trial in trials}) == len(trials)


def test_a_bowl_size_sweep_scales_the_radii_and_keeps_depth_and_wall() -> None:
    diameters_m = parse_diameters("0.09:0.22:0.01")
    assert len(diameters_m) == 14 and diameters_m[0] == 0.09 and diameters_m[-1] == 0.22
    grid = bowl_size_sweep(diameters_m, SweepTarget(bowl="PM", position="P3", trials=1))
    assert grid.bowls[:4] == ("D0.09", "D0.10", "D0.11", "D0.12") and grid.positions == ("P3",)
    base = PAPER_CONDITIONS.bowl("PM")
    for name, diameter_m in zip(grid.bowls, diameters_m, strict=True):
        bowl = grid.conditions.bowl(name)
        assert math.isclose(2 * bowl.top_radius_m, diameter_m)
        assert math.isclose(bowl.floor_radius_m / bowl.top_radius_m, 0.044 / 0.066)
        assert (bowl.depth_m, bowl.wall_thickness_m, bowl.rgba) == (
            base.depth_m,
            base.wall_thickness_m,
            base.rgba,
        )
    assert parse_diameters("0.12:0.13:0.005") == [0.12, 0.125, 0.13]
    small, large = (
        build_scene(trial.scene_config())
        for trial in build_grid(grid)
        if trial.bowl in ("D0.09", "D0.22") and trial.method == "avil"
    )
    assert small.bowl.top_radius_m == 0.045 and large.bowl.top_radius_m == 0.11
    assert len(small.food_qpos_adr) < len(large.food_qpos_adr)  # the food fills each bowl


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--sweep", "diagonal"], "unknown sweep 'diagonal'; valid: positions, bowl-size"),
        (["--sweep", "positions", "--sweep-step-m", "0"], "step must be at least 0.001 m"),
        (["--sweep", "positions", "--sweep-step-m", "-0.1"], "step must be at least 0.001 m"),
        (["--sweep", "positions", "--sweep-step-m", "0.9"], "has no point within reach"),
        (["--sweep", "bowl-size", "--sweep-diameters-m", "0.2:0.1:0.01"], "empty range"),
        (["--sweep", "bowl-size", "--sweep-diameters-m", "0.1:0.2:0"], "step must be at least"),
        (["--sweep", "bowl-size", "--sweep-diameters-m", "0.1:0.2"], "expected LOW:HIGH:STEP"),
        (["--sweep", "bowl-size", "--sweep-diameters-m", "0.05:0.2:0.01"], "leaves the bowl"),
        (["--sweep", "positions", "--bowl", "TG", "--bowl", "PS"], "at most one --bowl"),
        (["--sweep", "positions", "--position", "P1"], "no --position"),
        (["--sweep", "bowl-size", "--bowl", "XL"], "unknown bowl 'XL'"),
    ],
)
def test_bad_sweep_input_is_one_line_and_exit_code_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], arguments: list[str], message: str
) -> None:
    assert main(["--output", str(tmp_path / "out"), *arguments]) == 2
    error = capsys.readouterr().err
    assert error.startswith("avil-eval: ") and message in error
    assert error.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_distance_to_training_and_the_training_region() -> None:
    square = np.array([[0.0, 0.4], [0.2, 0.4], [0.2, 0.6], [0.0, 0.6]])
    points = np.array([[0.1, 0.5], [0.23, 0.5], [0.3, 0.5], [0.2, 0.64], [0.1, 0.3]])
    diagonal_m = math.hypot(0.1, 0.1)
    nearest = nearest_training_m(points, square)
    np.testing.assert_allclose(
        nearest, [diagonal_m, math.hypot(0.03, 0.1), diagonal_m, 0.04, diagonal_m]
    )
    np.testing.assert_allclose(hull_distances_m(points, square), [0.0, 0.03, 0.1, 0.04, 0.1])
    # Inside the hull; 3 cm past its edge; 10 cm past the hull but only 9.1 cm past the
    # 5 cm disc of a corner; within 5 cm of a placement; 9.1 cm past a corner's disc again.
    np.testing.assert_allclose(
        outside_training_region_m(points, square),
        [0.0, 0.03, diagonal_m - 0.05, 0.0, diagonal_m - 0.05],
        atol=1e-9,
    )
    line = np.array([[0.0, 0.5], [0.2, 0.5]])  # collinear placements: the hull is a segment
    np.testing.assert_allclose(
        hull_distances_m(np.array([[0.1, 0.53], [0.3, 0.5]]), line), [0.03, 0.1]
    )
    one = np.array([[0.0, 0.5]])
    np.testing.assert_allclose(outside_training_region_m(np.array([[0.0, 0.58]]), one), [0.03])
    assert [distance_bin(d) for d in (0.0, 0.019, 0.02, 0.07, 0.15, 0.2, 0.5)] == [
        "0–2 cm",
        "0–2 cm",
        "2–5 cm",
        "5–10 cm",
        "10–20 cm",
        ">20 cm",
        ">20 cm",
    ]


def _rows(scores: dict[str, dict[str, float]], key: str) -> list[dict]:
    return [
        {"method": method, key: name, "score": score}
        for name, by_method in scores.items()
        for method, score in by_method.items()
    ]


def test_the_goal_figures_split_points_inside_the_region_and_in_the_band() -> None:
    square = [[0.0, 0.4], [0.2, 0.4], [0.2, 0.6], [0.0, 0.6]]
    points = {"in": (0.1, 0.5), "edge": (0.2, 0.64), "band": (0.23, 0.5), "far": (0.5, 0.5)}
    conditions = PAPER_CONDITIONS.with_positions(points)
    scores = {
        "in": {"avil": 1.0, "baseline": 0.0},
        "edge": {"avil": 0.7, "baseline": 1.0},
        "band": {"avil": 0.7, "baseline": 0.0},
        "far": {"avil": 0.0, "baseline": 1.0},
    }
    summary = summarize_positions(_rows(scores, "position"), conditions, square)
    regions = {point["name"]: point["region"] for point in summary["points"]}
    assert regions == {"in": "inside", "edge": "inside", "band": "band", "far": "beyond"}
    assert summary["goal"]["inside"]["avil"] == {"points": 2, "mean": 0.85, "lowest": 0.7}
    assert summary["goal"]["band"]["baseline"] == {"points": 1, "mean": 0.0, "lowest": 0.0}
    by_distance = summary["success_by_distance"]
    assert by_distance["2–5 cm"] == {"avil": 0.7, "baseline": 1.0}  # "edge", 4 cm out
    assert by_distance["10–20 cm"] == {"avil": 0.85, "baseline": 0.0}  # "in" and "band"
    assert by_distance["0–2 cm"] == {"avil": None, "baseline": None}


def test_a_tiny_positions_sweep_runs_and_writes_its_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    output = tmp_path / "sweep"
    arguments = ["--output", str(output), "--sweep", "positions", "--sweep-step-m", "0.6"]
    assert main([*arguments, "--trials", "1", "--workers", "2"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == str(output / SWEEP_MD)
    rows = [json.loads(line) for line in (output / "results.jsonl").read_text().splitlines()]
    assert len(rows) == 3 and {row["method"] for row in rows} == {"baseline"}
    summary = json.loads((output / SWEEP_JSON).read_text())
    assert sorted(point["name"] for point in summary["points"]) == sorted(
        ["x+0.00_y+0.60", "x+0.60_y+0.00", "x-0.60_y+0.00"]
    )
    assert "goal" not in summary and "no distances to training" in (output / SWEEP_MD).read_text()
    heat_map = output / heat_map_png("baseline")
    assert heat_map.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = cv2.imread(str(heat_map))
    assert image.shape[0] > 300 and image.shape[1] > 500 and image.std() > 20

    placed = {contract.SCENE_KEY_PLACED_BOWL_XY: [[0.0, 0.55], [0.02, 0.56], [-0.4, 0.4]]}
    grid = positions_sweep(0.6, BASELINE)
    with_training = write_sweep_report("positions", rows, grid.conditions, placed, output)
    near = {point["name"]: point["nearest_training_m"] for point in with_training["points"]}
    assert near["x+0.00_y+0.60"] == round(math.hypot(0.02, 0.04), 4) and near[
        "x+0.60_y+0.00"
    ] == round(math.hypot(0.58, 0.56), 4)
    assert cv2.imread(str(output / DISTANCE_CURVE_PNG)).shape[0] > 300


def test_a_bowl_size_report_marks_the_training_bowls(tmp_path: Path) -> None:
    grid = bowl_size_sweep(parse_diameters("0.12:0.18:0.03"), SweepTarget())
    scores = {"D0.12": {"avil": 1.0}, "D0.15": {"avil": 0.7}, "D0.18": {"avil": 0.0}}
    trained = {"bowl": ["TG", "PL", "lab_bowl"]}
    summary = write_sweep_report(
        "bowl-size", _rows(scores, "bowl"), grid.conditions, trained, tmp_path
    )
    assert summary["training_diameters_m"] == {"TG": 0.14, "PL": 0.172}
    assert [size["top_diameter_m"] for size in summary["sizes"]] == [0.12, 0.15, 0.18]
    assert "| D0.15 | 15 | 0.70 |" in (tmp_path / SWEEP_MD).read_text()
    assert cv2.imread(str(tmp_path / BOWL_SIZE_PNG)).shape[0] > 300


def parse_config(argv: list[str]) -> tuple[EvaluationConfig, str | None]:
    args = build_parser().parse_args(argv)
    return config_from_args(args), args.sweep


def test_a_conditions_file_names_a_labs_bowl_and_position(tmp_path: Path) -> None:
    output = ["--output", str(tmp_path / "out"), "--conditions", str(EXAMPLE_CONDITIONS_FILE)]
    config, sweep = parse_config([*output, "--bowl", "soup_bowl", "--position", "near_left"])
    assert sweep is None
    trials = build_grid(config.grid)
    assert {(t.bowl, t.position) for t in trials} == {("soup_bowl", "near_left")}
    scene = build_scene(trials[0].scene_config())
    assert scene.bowl.top_radius_m == 0.08
    every, _ = parse_config([*output, "--no-distractor-test"])
    assert {t.bowl for t in build_grid(every.grid)} == {"TG", "PS", "PM", "PL", "soup_bowl"}
    positions = {t.position for t in build_grid(every.grid)}
    assert positions == {"P1", "P2", "P3", "near_left", "far_right"}
    sizes, sweep = parse_config([*output, "--sweep", "bowl-size", "--bowl", "soup_bowl"])
    assert sweep == "bowl-size"
    assert sizes.grid.conditions.bowl("D0.12").floor_radius_m == pytest.approx(0.06 * 0.10 / 0.16)


def test_a_bad_conditions_file_is_one_line_and_exit_code_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    lab = tmp_path / "lab.toml"
    lab.write_text("[positions]\nbehind = [0.0, -0.4]\n")
    assert main(["--output", str(tmp_path / "out"), "--conditions", str(lab)]) == 2
    error = capsys.readouterr().err
    assert error.startswith(f"avil-eval: {lab}: positions.behind") and error.count("\n") == 1
