"""Where on the table a bowl can stand: the reachable band around the robot and regions in it.

A region is an annular sector around the robot base (world frame: origin at the base, +x to
the robot's left as the camera sees it, +y away from the robot over the table): bowl centres
at a distance `radius_range_m` from the base and a bearing `bearing_range_deg` measured from
+x towards +y. The paper's P1 (bearing 90°), P2 (17°) and P3 (131°) all lie 0.50–0.53 m out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

REACH_RADIUS_RANGE_M = (0.30, 0.72)
"""Distance of a bowl centre from the robot base at which the spoon can scoop the whole
bowl: nearer, the wrist folds over the base; farther, the arm stretches past its reach."""


def check_reachable(xy_m: tuple[float, float], where: str) -> None:
    """Refuse a bowl centre the spoon cannot scoop at, naming `where` it came from."""
    radius_m = math.hypot(*xy_m)
    low, high = REACH_RADIUS_RANGE_M
    if not low <= radius_m <= high or xy_m[1] < 0:
        raise ValueError(
            f"{where}: ({xy_m[0]:g}, {xy_m[1]:g}) m is out of reach: a bowl centre must lie "
            f"in front of the robot (y >= 0), {low:g}–{high:g} m from its base "
            f"(this one is {radius_m:.2f} m)"
        )


@dataclass(frozen=True)
class TableRegion:
    """An annular sector of the table around the robot base where bowls are placed."""

    radius_range_m: tuple[float, float] = (0.42, 0.62)
    bearing_range_deg: tuple[float, float] = (10.0, 140.0)

    def __post_init__(self) -> None:
        (r_low, r_high), (b_low, b_high) = self.radius_range_m, self.bearing_range_deg
        if not r_low < r_high or not b_low < b_high:
            raise ValueError(
                f"table region: radius {r_low:g}–{r_high:g} m and bearing {b_low:g}–{b_high:g}° "
                "must each be a range low < high"
            )
        reach_low, reach_high = REACH_RADIUS_RANGE_M
        if r_low < reach_low or r_high > reach_high or b_low < 0 or b_high > 180:
            raise ValueError(
                f"table region: radius {r_low:g}–{r_high:g} m, bearing {b_low:g}–{b_high:g}° "
                f"leaves the reachable table ({reach_low:g}–{reach_high:g} m, 0–180°)"
            )

    def contains(self, xy_m: np.ndarray) -> np.ndarray:
        """Whether each (x, y) row of `xy_m` lies in the region (its edges included)."""
        xy_m = np.atleast_2d(xy_m)
        radius_m = np.hypot(xy_m[:, 0], xy_m[:, 1])
        bearing_deg = np.degrees(np.arctan2(xy_m[:, 1], xy_m[:, 0]))
        edge = 1e-9
        return (
            (self.radius_range_m[0] - edge <= radius_m)
            & (radius_m <= self.radius_range_m[1] + edge)
            & (self.bearing_range_deg[0] - edge <= bearing_deg)
            & (bearing_deg <= self.bearing_range_deg[1] + edge)
        )

    def uniform_points(self, count: int, rng: np.random.Generator) -> np.ndarray:
        """(count, 2) bowl centres uniform over the region's area."""
        r_low, r_high = self.radius_range_m
        radius_m = np.sqrt(rng.uniform(r_low**2, r_high**2, size=count))
        bearing_rad = np.radians(rng.uniform(*self.bearing_range_deg, size=count))
        return np.column_stack([radius_m * np.cos(bearing_rad), radius_m * np.sin(bearing_rad)])

    def lattice_points(self, spacing_m: float) -> np.ndarray:
        """Bowl centres on rings `spacing_m` apart, each ring's points about `spacing_m`
        apart along it, the outermost and innermost rings on the region's edges."""
        if spacing_m <= 0:
            raise ValueError(f"lattice spacing must be > 0 m, got {spacing_m:g}")
        r_low, r_high = self.radius_range_m
        rings = max(2, round((r_high - r_low) / spacing_m) + 1)
        points = []
        for radius_m in np.linspace(r_low, r_high, rings):
            arc_m = radius_m * np.radians(self.bearing_range_deg[1] - self.bearing_range_deg[0])
            count = max(2, round(arc_m / spacing_m) + 1)
            for bearing_deg in np.linspace(*self.bearing_range_deg, count):
                bearing_rad = np.radians(bearing_deg)
                points.append((radius_m * np.cos(bearing_rad), radius_m * np.sin(bearing_rad)))
        return np.array(points)


def reachable_grid(step_m: float, margin_m: float = 0.0) -> np.ndarray:
    """(n, 2) points of a square grid `step_m` apart over the reachable table, for sweeps;
    the grid's lines run through the robot base (x = 0 is the centreline), and `margin_m`
    keeps the points that far inside the reach band."""
    if step_m <= 0:
        raise ValueError(f"grid step must be > 0 m, got {step_m:g}")
    low, high = REACH_RADIUS_RANGE_M
    steps = math.floor(high / step_m + 1e-9)
    coordinates = step_m * np.arange(-steps, steps + 1)
    points = np.array([(x, y) for y in coordinates if y >= 0 for x in coordinates])
    radius_m = np.hypot(points[:, 0], points[:, 1])
    return points[(radius_m >= low + margin_m) & (radius_m <= high - margin_m)]
