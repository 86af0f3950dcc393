"""The table region bowls are placed in: points inside it, the paper's positions in the
default one, and a region or point out of reach refused in one line."""

from __future__ import annotations

import numpy as np
import pytest

from collector.sim.conditions import POSITIONS_M
from collector.sim.table_region import (
    REACH_RADIUS_RANGE_M,
    TableRegion,
    check_reachable,
    reachable_grid,
)


def test_the_default_region_holds_the_papers_three_positions() -> None:
    assert TableRegion().contains(np.array(list(POSITIONS_M.values()))).all()


def test_uniform_points_cover_the_region_and_only_it() -> None:
    region = TableRegion(radius_range_m=(0.40, 0.60), bearing_range_deg=(20.0, 160.0))
    points = region.uniform_points(20000, np.random.default_rng(0))
    assert region.contains(points).all()
    radius_m = np.hypot(points[:, 0], points[:, 1])
    # uniform by area: more points on the outer half of the ring than on the inner half
    outer = np.mean(radius_m > 0.50)
    assert 0.535 < outer < 0.565  # (0.60² − 0.50²) / (0.60² − 0.40²) = 0.55; by radius: 0.5
    bearing = np.degrees(np.arctan2(points[:, 1], points[:, 0]))
    assert bearing.min() < 22 and bearing.max() > 158


def test_lattice_points_span_the_region_about_spacing_apart() -> None:
    region = TableRegion()
    points = region.lattice_points(0.08)
    assert region.contains(points).all()
    gaps_m = [np.sort(np.linalg.norm(points - point, axis=1))[1] for point in points]
    assert 0.05 < np.median(gaps_m) < 0.09
    radius_m = np.hypot(points[:, 0], points[:, 1])
    assert np.isclose(radius_m.min(), 0.42) and np.isclose(radius_m.max(), 0.62)


def test_the_sweep_grid_stays_in_reach() -> None:
    points = reachable_grid(0.1)
    radius_m = np.hypot(points[:, 0], points[:, 1])
    assert len(points) > 40
    assert radius_m.min() >= REACH_RADIUS_RANGE_M[0] and radius_m.max() <= REACH_RADIUS_RANGE_M[1]
    assert (points[:, 1] >= 0).all()


@pytest.mark.parametrize(
    ("radius_m", "bearing_deg", "message"),
    [
        ((0.2, 0.6), (10.0, 140.0), "leaves the reachable table"),
        ((0.4, 0.9), (10.0, 140.0), "leaves the reachable table"),
        ((0.4, 0.6), (-20.0, 140.0), "leaves the reachable table"),
        ((0.6, 0.4), (10.0, 140.0), "must each be a range low < high"),
        ((0.4, 0.6), (90.0, 90.0), "must each be a range low < high"),
    ],
)
def test_a_region_out_of_reach_or_empty_is_refused(
    radius_m: tuple[float, float], bearing_deg: tuple[float, float], message: str
) -> None:
    with pytest.raises(ValueError, match=message) as error:
        TableRegion(radius_range_m=radius_m, bearing_range_deg=bearing_deg)
    assert "\n" not in str(error.value)


def test_a_point_behind_the_robot_is_out_of_reach() -> None:
    with pytest.raises(ValueError, match=r"here: \(0, -0.5\) m is out of reach"):
        check_reachable((0.0, -0.5), "here")
    check_reachable((0.0, 0.5), "here")
