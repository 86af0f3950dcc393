"""`avil-demos --region`: each episode's bowl at its own point of a table region, the
scripted expert scooping there, the point carried in the recording's metadata."""

from __future__ import annotations

import json

import numpy as np
import pytest

from collector.expert.cli import main
from collector.expert.demos import REGION_POSITION, SUMMARY_FILE, DemosConfig
from collector.recording import contract
from collector.recording.reader import open_recording
from collector.sim.conditions import POSITIONS_M
from collector.sim.table_region import TableRegion


def test_region_episodes_get_their_own_seeded_points_inside_the_region(tmp_path):
    region = TableRegion(radius_range_m=(0.45, 0.60), bearing_range_deg=(30.0, 150.0))
    config = DemosConfig(folder=tmp_path, episodes=9, region=region, seed=3)
    planned = config.planned_episodes()

    points = np.array([scene.conditions.position_m(REGION_POSITION) for _, scene, _ in planned])
    assert region.contains(points).all()
    assert len({tuple(point) for point in points}) == 9
    assert {condition.position for condition, _, _ in planned} == {REGION_POSITION}
    again = DemosConfig(folder=tmp_path, episodes=9, region=region, seed=3).region_points_m()
    np.testing.assert_array_equal(points, again)
    other = DemosConfig(folder=tmp_path, episodes=9, region=region, seed=4).region_points_m()
    assert not np.allclose(points, other)


def test_a_lattice_gives_every_point_once_before_repeating(tmp_path):
    region = TableRegion()
    lattice = region.lattice_points(0.12)
    config = DemosConfig(
        folder=tmp_path,
        episodes=len(lattice) + 2,
        region=region,
        region_layout="lattice",
        lattice_spacing_m=0.12,
    )
    points = config.region_points_m()
    first_round = {tuple(point) for point in points[: len(lattice)]}
    assert first_round == {tuple(point) for point in lattice}


def test_cli_records_a_scoop_at_a_region_point_between_the_papers_positions(tmp_path):
    arguments = ["--episodes", "1", "--region", "--quiet", "--hold-s", "1.0"]
    region = ["--region-radius-m", "0.46", "0.52", "--region-bearing-deg", "45", "60"]
    assert main([str(tmp_path), *arguments, *region]) == 0

    summary = json.loads((tmp_path / SUMMARY_FILE).read_text())
    [episode] = summary["episodes"]
    assert episode["condition"] == "TG/granular/region"
    assert episode["score"] >= 0.7  # the expert scoops away from P1-P3 too
    with open_recording(tmp_path / episode["file"]) as recording:
        scene = recording.scene_config
    nominal = np.array(scene["conditions"]["positions_m"][REGION_POSITION])
    placed = np.array(scene[contract.SCENE_KEY_PLACED_BOWL_XY])
    assert np.abs(placed - nominal).max() <= scene["jitter_m"]
    assert min(np.linalg.norm(nominal - np.array(xy)) for xy in POSITIONS_M.values()) > 0.15


@pytest.mark.parametrize(
    ("arguments", "expected"),
    [
        (["--region", "--region-radius-m", "0.1", "0.5"], "leaves the reachable table"),
        (["--region", "--region-layout", "lattice", "--lattice-spacing-m", "0"], "spacing"),
        (["--distractor-set", "cutlery"], "unknown distractor set 'cutlery'; valid: paper"),
    ],
)
def test_cli_refuses_a_bad_region_in_one_line(tmp_path, capsys, arguments, expected):
    assert main([str(tmp_path), "--episodes", "1", "--quiet", *arguments]) == 2
    error = capsys.readouterr().err.strip()
    assert expected in error and "\n" not in error
    assert not list(tmp_path.glob(f"*{contract.RECORDING_SUFFIX}"))
