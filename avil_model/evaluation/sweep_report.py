"""The report of a generalisation sweep: sweep.md, sweep.json and PNGs beside results.jsonl.

Positions sweep: each point's mean success per method, its distance to the nearest training
bowl placement (from the checkpoint), a heat map per method on the table's x–y plane and a
curve of success against that distance. Its goal figures are each method's success inside
the training region and in the band up to `BAND_M` outside it, where the training region is
the convex hull of the training placements together with a disc of `NEAR_TRAINING_M` (5 cm)
around each placement: the area the demonstrations spanned, and near each one of them.

Bowl-size sweep: success against the bowl's top diameter, one line per method, the training
bowls' diameters marked.
"""

from __future__ import annotations

import bisect
import itertools
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.patches import Rectangle, Wedge
from matplotlib.path import Path as PolygonPath

from avil_model.training.trained_conditions import NEAR_TRAINING_M
from collector.recording import contract
from collector.sim.conditions import ConditionSet
from collector.sim.table_region import REACH_RADIUS_RANGE_M

SWEEP_MD = "sweep.md"
SWEEP_JSON = "sweep.json"
DISTANCE_CURVE_PNG = "sweep_distance.png"
BOWL_SIZE_PNG = "sweep_bowl_size.png"
BAND_M = 0.05
"""The goal's band outside the training region: points up to this far beyond it."""
DISTANCE_BIN_EDGES_M = (0.0, 0.02, 0.05, 0.10, 0.20)
"""Bins of the distance to the nearest training placement: 0–2, 2–5, 5–10, 10–20, >20 cm."""
REGION_DEFINITION = (
    "the training region is the convex hull of the training bowl placements together with "
    f"the points within {NEAR_TRAINING_M * 100:g} cm of a placement; the band is the points "
    f"up to {BAND_M * 100:g} cm outside it"
)


def heat_map_png(method: str) -> str:
    return f"sweep_positions_{method}.png"


def _mean(scores: Iterable[float]) -> float | None:
    values = list(scores)
    return sum(values) / len(values) if values else None


def _means_by(rows: list[dict[str, Any]], key: str) -> dict[str, dict[str, float | None]]:
    """{condition name: {method: mean score}} over the rows' `key` field."""
    methods = sorted({row["method"] for row in rows})
    names = dict.fromkeys(row[key] for row in rows)
    return {
        name: {
            method: _mean(r["score"] for r in rows if r[key] == name and r["method"] == method)
            for method in methods
        }
        for name in names
    }


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """The (k, 2) vertices of the points' convex hull, counter-clockwise (Andrew's monotone
    chain); fewer than 3 vertices when the points are one point or lie on a line."""
    points = sorted({(float(x), float(y)) for x, y in points_xy})
    if len(points) < 3:
        return np.array(points)

    def turn(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def half(ordered: list[tuple[float, float]]) -> list[tuple[float, float]]:
        chain: list[tuple[float, float]] = []
        for point in ordered:
            while len(chain) >= 2 and turn(chain[-2], chain[-1], point) <= 0:
                chain.pop()
            chain.append(point)
        return chain[:-1]

    return np.array(half(points) + half(points[::-1]))


def _segment_distances_m(points: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Distance of each point to the segment start–end."""
    direction = end - start
    length_sq = float(direction @ direction)
    along = np.zeros(len(points)) if length_sq == 0 else (points - start) @ direction / length_sq
    closest = start + np.clip(along, 0.0, 1.0)[:, None] * direction
    return np.linalg.norm(points - closest, axis=1)


def hull_distances_m(points_xy: np.ndarray, placed_xy_m: np.ndarray) -> np.ndarray:
    """Distance of each point to the convex hull of the placements (0 inside it)."""
    points = np.atleast_2d(np.asarray(points_xy, dtype=float))
    hull = convex_hull(np.asarray(placed_xy_m, dtype=float))
    edges = list(zip(hull, np.roll(hull, -1, axis=0), strict=True)) if len(hull) > 1 else []
    distances = np.min(
        [_segment_distances_m(points, start, end) for start, end in edges or [(hull[0], hull[0])]],
        axis=0,
    )
    if len(hull) >= 3:
        distances[PolygonPath(hull).contains_points(points)] = 0.0
    return distances


def nearest_training_m(points_xy: np.ndarray, placed_xy_m: np.ndarray) -> np.ndarray:
    """Distance of each point to the nearest training placement."""
    points = np.atleast_2d(np.asarray(points_xy, dtype=float))
    placed = np.atleast_2d(np.asarray(placed_xy_m, dtype=float))
    return np.min(np.linalg.norm(points[:, None, :] - placed[None, :, :], axis=2), axis=1)


def outside_training_region_m(points_xy: np.ndarray, placed_xy_m: np.ndarray) -> np.ndarray:
    """How far each point lies outside the training region (see `REGION_DEFINITION`); 0
    inside it."""
    near_discs = np.maximum(nearest_training_m(points_xy, placed_xy_m) - NEAR_TRAINING_M, 0.0)
    return np.minimum(hull_distances_m(points_xy, placed_xy_m), near_discs)


def distance_bins() -> list[str]:
    """The labels of the `DISTANCE_BIN_EDGES_M` bins, nearest first."""
    edges_cm = [edge * 100 for edge in DISTANCE_BIN_EDGES_M]
    pairs = itertools.pairwise(edges_cm)
    return [f"{low:g}–{high:g} cm" for low, high in pairs] + [f">{edges_cm[-1]:g} cm"]


def distance_bin(distance_m: float) -> str:
    """The label of the bin `distance_m` falls in (a bin holds its low edge)."""
    return distance_bins()[bisect.bisect_right(DISTANCE_BIN_EDGES_M[1:], distance_m)]


def _goal_figures(
    points: list[dict[str, Any]], methods: list[str], selected: str
) -> dict[str, dict[str, Any]]:
    """Per method: mean, lowest point and point count over the points in `selected`."""
    inside = [point for point in points if point["region"] == selected]
    figures = {}
    for method in methods:
        means = [point["means"][method] for point in inside if point["means"][method] is not None]
        figures[method] = {
            "points": len(means),
            "mean": _mean(means),
            "lowest": min(means) if means else None,
        }
    return figures


def summarize_positions(
    rows: list[dict[str, Any]], conditions: ConditionSet, placed_xy_m: list[list[float]]
) -> dict[str, Any]:
    """Per point and method the mean success; with training placements, each point's distance
    to them, the success per distance bin and the goal figures."""
    methods = sorted({row["method"] for row in rows})
    means = _means_by(rows, contract.SCENE_KEY_POSITION)
    names = list(means)
    xy = np.array([conditions.position_m(name) for name in names], dtype=float).reshape(-1, 2)
    points: list[dict[str, Any]] = [
        {"name": name, "xy_m": [float(x), float(y)], "means": means[name]}
        for name, (x, y) in zip(names, xy, strict=True)
    ]
    summary: dict[str, Any] = {
        "sweep": "positions",
        "methods": methods,
        "trials": len(rows),
        "training_placements_xy_m": placed_xy_m,
        "region_definition": REGION_DEFINITION,
        "points": points,
    }
    if not placed_xy_m or not points:
        return summary
    nearest = nearest_training_m(xy, np.array(placed_xy_m))
    outside = outside_training_region_m(xy, np.array(placed_xy_m))
    for point, nearest_m, outside_m in zip(points, nearest, outside, strict=True):
        point["nearest_training_m"] = round(float(nearest_m), 4)
        point["outside_region_m"] = round(float(outside_m), 4)
        point["bin"] = distance_bin(float(nearest_m))
        point["region"] = (
            "inside" if outside_m == 0 else "band" if outside_m <= BAND_M else "beyond"
        )
    bin_of = {point["name"]: point["bin"] for point in points}
    summary["success_by_distance"] = {
        label: {
            method: _mean(
                row["score"]
                for row in rows
                if row["method"] == method and bin_of[row[contract.SCENE_KEY_POSITION]] == label
            )
            for method in methods
        }
        for label in distance_bins()
    }
    summary["goal"] = {
        "inside": _goal_figures(points, methods, "inside"),
        "band": _goal_figures(points, methods, "band"),
    }
    return summary


def summarize_bowl_sizes(
    rows: list[dict[str, Any]], conditions: ConditionSet, trained_bowls: list[str]
) -> dict[str, Any]:
    """Per bowl size and method the mean success, and the training bowls' diameters."""
    means = _means_by(rows, contract.SCENE_KEY_BOWL)
    sizes = [
        {
            "name": name,
            "top_diameter_m": round(2 * conditions.bowl(name).top_radius_m, 6),
            "means": means[name],
        }
        for name in means
    ]
    return {
        "sweep": "bowl-size",
        "methods": sorted({row["method"] for row in rows}),
        "trials": len(rows),
        "sizes": sorted(sizes, key=lambda size: size["top_diameter_m"]),
        "training_diameters_m": {
            name: round(2 * conditions.bowls[name].top_radius_m, 6)
            for name in trained_bowls
            if name in conditions.bowls
        },
    }


def _format(value: float | None) -> str:
    return "–" if value is None else f"{value:.2f}"


def markdown_table(header: list[str], body: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(cells) + " |" for cells in body] + [""]


def _positions_markdown(summary: dict[str, Any]) -> list[str]:
    methods = summary["methods"]
    lines = ["# Positions sweep", ""]
    lines += [f"![{m}]({heat_map_png(m)})" for m in methods] + [""]
    if "goal" not in summary:
        lines += [
            "No training placements (no checkpoint, or one that does not say where its "
            "training bowls stood): no distances to training.",
            "",
        ]
    else:
        lines += [f"![success against distance]({DISTANCE_CURVE_PNG})", ""]
        lines += [f"Goal figures: {REGION_DEFINITION}.", ""]
        body = [
            [
                method,
                *(
                    f"{_format(goal[method]['mean'])} (lowest {_format(goal[method]['lowest'])}, "
                    f"{goal[method]['points']} points)"
                    for goal in (summary["goal"]["inside"], summary["goal"]["band"])
                ),
            ]
            for method in methods
        ]
        lines += markdown_table(
            ["method", "inside the training region", "band 0–5 cm outside"], body
        )
        body = [
            [label, *(_format(means[m]) for m in methods)]
            for label, means in summary["success_by_distance"].items()
        ]
        lines += ["## Success against distance to the nearest training placement", ""]
        lines += markdown_table(["distance", *methods], body)
    lines += ["## Per point", ""]
    header = ["point", "x (m)", "y (m)", "nearest training (cm)", "region", *methods]
    body = [
        [
            point["name"],
            f"{point['xy_m'][0]:.2f}",
            f"{point['xy_m'][1]:.2f}",
            f"{point['nearest_training_m'] * 100:.1f}" if "nearest_training_m" in point else "–",
            point.get("region", "–"),
            *(_format(point["means"][m]) for m in methods),
        ]
        for point in sorted(summary["points"], key=lambda p: p.get("nearest_training_m", 0.0))
    ]
    return lines + markdown_table(header, body)


def _bowl_size_markdown(summary: dict[str, Any]) -> list[str]:
    methods = summary["methods"]
    lines = ["# Bowl-size sweep", "", f"![success against diameter]({BOWL_SIZE_PNG})", ""]
    trained = summary["training_diameters_m"]
    if trained:
        marked = ", ".join(f"{name} {d * 100:g} cm" for name, d in trained.items())
        lines += [f"Training bowls: {marked}.", ""]
    body = [
        [size["name"], f"{size['top_diameter_m'] * 100:g}"]
        + [_format(size["means"][m]) for m in methods]
        for size in summary["sizes"]
    ]
    return lines + markdown_table(["bowl", "top diameter (cm)", *methods], body)


def plot_heat_map(summary: dict[str, Any], method: str, path: Path) -> None:
    """The table seen from above: a square per point coloured by the method's success."""
    points = summary["points"]
    xy = np.array([point["xy_m"] for point in points])
    gaps = np.linalg.norm(xy[:, None] - xy[None], axis=2)
    cell_m = float(gaps[gaps > 1e-9].min()) if len(xy) > 1 else 0.05
    figure, axes = plt.subplots(figsize=(6.4, 4.4))
    low, high = REACH_RADIUS_RANGE_M
    reach = Wedge((0, 0), high, 0, 180, width=high - low, color="0.93", zorder=0, label="reach")
    axes.add_patch(reach)
    squares = PatchCollection(
        [Rectangle((x - cell_m / 2, y - cell_m / 2), cell_m, cell_m) for x, y in xy],
        cmap="RdYlGn",
        edgecolor="white",
    )
    scores = [point["means"][method] for point in points]
    squares.set_array(np.array([np.nan if s is None else s for s in scores], dtype=float))
    squares.set_clim(0.0, 1.0)
    axes.add_collection(squares)
    figure.colorbar(squares, ax=axes, label="success")
    placed = np.array(summary["training_placements_xy_m"]).reshape(-1, 2)
    if len(placed):
        axes.plot(placed[:, 0], placed[:, 1], "k.", markersize=3, label="training bowls")
    axes.plot(0, 0, "k^", markersize=10, label="robot base")
    half_width_m = max(high, float(np.abs(xy[:, 0]).max()) + cell_m / 2) + 0.03
    axes.set_xlim(-half_width_m, half_width_m)
    axes.set_ylim(min(-0.1, float(xy[:, 1].min()) - cell_m / 2), half_width_m)
    axes.set_aspect("equal")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m), away from the robot")
    axes.set_title(f"{method}: success over the table")
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_line_chart(
    path: Path,
    title: str,
    xlabel: str,
    x_values: list[Any],
    series: Mapping[str, list[float | None]],
    marks: Mapping[str, float] | None = None,
    intervals: Mapping[str, list[tuple[float, float] | None]] | None = None,
) -> None:
    """Success per x value, a line per method; `marks` draws labelled dashed verticals,
    `intervals` (low, high) per method and x value draws error bars."""
    figure, axes = plt.subplots(figsize=(6, 3.6))
    for method, values in series.items():
        y = np.array([np.nan if v is None else v for v in values], dtype=float)
        bounds = (intervals or {}).get(method)
        if bounds is None:
            axes.plot(x_values, y, marker="o", label=method)
            continue
        low = np.array([np.nan if b is None else b[0] for b in bounds], dtype=float)
        high = np.array([np.nan if b is None else b[1] for b in bounds], dtype=float)
        error = np.nan_to_num(np.vstack([y - low, high - y]))
        axes.errorbar(x_values, y, yerr=error, marker="o", capsize=3, label=method)
    for label, x in (marks or {}).items():
        axes.axvline(x, color="0.5", linestyle="--")
        axes.text(x, 1.02, label, ha="center", fontsize=8, color="0.3")
    axes.set_ylim(0, 1.08)
    axes.set_xlabel(xlabel)
    axes.set_ylabel("success")
    axes.set_title(title)
    axes.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def write_sweep_report(
    sweep: str,
    rows: list[dict[str, Any]],
    conditions: ConditionSet,
    trained: Mapping[str, list[Any]],
    output: Path,
) -> dict[str, Any]:
    """Write sweep.md, sweep.json and the sweep's PNGs into `output`; return the summary.

    `trained` is `trained_conditions(checkpoint)`, or empty without a checkpoint."""
    output.mkdir(parents=True, exist_ok=True)
    if sweep == "positions":
        placed = list(trained.get(contract.SCENE_KEY_PLACED_BOWL_XY, []))
        summary = summarize_positions(rows, conditions, placed)
        for method in summary["methods"]:
            plot_heat_map(summary, method, output / heat_map_png(method))
        if "success_by_distance" in summary:
            by_distance = summary["success_by_distance"]
            plot_line_chart(
                output / DISTANCE_CURVE_PNG,
                "Success against distance to the nearest training bowl",
                "distance to the nearest training placement",
                list(by_distance),
                {m: [by_distance[label][m] for label in by_distance] for m in summary["methods"]},
            )
        markdown = _positions_markdown(summary)
    else:
        summary = summarize_bowl_sizes(rows, conditions, list(trained.get("bowl", [])))
        sizes = summary["sizes"]
        plot_line_chart(
            output / BOWL_SIZE_PNG,
            "Success against bowl size",
            "top diameter (cm)",
            [size["top_diameter_m"] * 100 for size in sizes],
            {m: [size["means"][m] for size in sizes] for m in summary["methods"]},
            {name: d * 100 for name, d in summary["training_diameters_m"].items()},
        )
        markdown = _bowl_size_markdown(summary)
    (output / SWEEP_JSON).write_text(json.dumps(summary, indent=2))
    (output / SWEEP_MD).write_text("\n".join(markdown))
    return summary
