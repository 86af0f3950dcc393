"""The command-line options that stand the demos' bowls over a table region, shared by
`avil-demos` and `avil-pipeline` so that both spell and check them the same way."""

from __future__ import annotations

import argparse

from collector.expert.demos import REGION_LAYOUTS
from collector.sim.table_region import TableRegion

_RADIUS_HELP = "the region's distance from the robot base, m"
_BEARING_HELP = (
    "the region's bearing from the robot's +x axis towards +y, degrees; the paper's P2 is at "
    "17, P1 at 90, P3 at 131"
)


def add_region_arguments(
    parser: argparse.ArgumentParser, layout_default: str, lattice_spacing_default_m: float
) -> None:
    """--region, its extent (--region-radius-m, --region-bearing-deg) and its layout
    (--region-layout, --lattice-spacing-m)."""
    region = TableRegion()
    parser.add_argument(
        "--region",
        action="store_true",
        help="stand each demo's bowl at its own point of a table region (by default "
        "0.42-0.62 m from the robot base, bearings 10-140 degrees, around P1-P3) instead of "
        "at named positions ± the jitter",
    )
    extents = (
        ("--region-radius-m", region.radius_range_m, ("NEAR", "FAR"), _RADIUS_HELP),
        ("--region-bearing-deg", region.bearing_range_deg, ("FROM", "TO"), _BEARING_HELP),
    )
    for flag, default, metavar, meaning in extents:
        parser.add_argument(
            flag,
            nargs=2,
            type=float,
            default=list(default),
            metavar=metavar,
            help=f"with --region: {meaning} (default: %(default)s)",
        )
    parser.add_argument(
        "--region-layout",
        choices=REGION_LAYOUTS,
        default=layout_default,
        help="with --region: bowls uniform over the region's area, or on a lattice's points "
        "in a seeded order, each jittered (default: %(default)s)",
    )
    parser.add_argument(
        "--lattice-spacing-m",
        type=float,
        default=lattice_spacing_default_m,
        help="with --region-layout lattice: distance between lattice points, m "
        "(default: %(default)s)",
    )


def region_from_arguments(arguments: argparse.Namespace) -> TableRegion | None:
    """The region the parsed options name, or None without --region; a region that leaves
    the reachable table, or an extent given without --region, raises ValueError."""
    if not arguments.region:
        default = TableRegion()
        extent = (tuple(arguments.region_radius_m), tuple(arguments.region_bearing_deg))
        if extent != (default.radius_range_m, default.bearing_range_deg):
            raise ValueError("--region-radius-m and --region-bearing-deg need --region")
        return None
    return TableRegion(
        radius_range_m=tuple(arguments.region_radius_m),
        bearing_range_deg=tuple(arguments.region_bearing_deg),
    )
