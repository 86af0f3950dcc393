"""One sweep report over several trainings: the sweep folders of different runs combined.

Each run's positions are classed against that run's own training placements, as its own
sweep report classes them (inside the training region, the band up to `BAND_M` outside
it, beyond; the distance bin to the nearest placement): a point inside one training's
region can lie in another's band. A method's figure for a class is then the mean over the
runs of each run's mean over its trials at the points of that class, with the two-level
bootstrap interval of `intervals` (runs, then trials within a run) and the paired
AVIL − baseline difference, exactly as the grid's combined report computes a group. The
lowest point of a class is the lowest point mean any run has in it: the goal asks for
every point.

The heat maps show each point's mean over the runs that swept it, with every run's training
placements. A bowl-size sweep combines per size the same way.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

from avil_model.evaluation.intervals import BootstrapConfig
from avil_model.evaluation.report import format_interval, group_entry
from avil_model.evaluation.runs import RUN_FIELD, load_run, tag_run
from avil_model.evaluation.sweep_report import (
    BOWL_SIZE_PNG,
    DISTANCE_CURVE_PNG,
    REGION_DEFINITION,
    SWEEP_JSON,
    SWEEP_MD,
    distance_bins,
    heat_map_png,
    markdown_table,
    plot_heat_map,
    plot_line_chart,
)
from collector.recording import contract

REGIONS: tuple[str, ...] = ("inside", "band")
"""The classes the goal figures cover (see `sweep_report.REGION_DEFINITION`)."""


def load_sweep(folder: Path) -> dict[str, Any]:
    """The sweep.json `avil-eval --sweep` wrote into `folder`; a one-line error otherwise."""
    path = folder / SWEEP_JSON
    if not path.is_file():
        raise ValueError(f"{folder}: no {SWEEP_JSON}; give a folder avil-eval --sweep wrote")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not JSON ({error.msg}, line {error.lineno})") from None


def is_sweep_folder(folder: Path) -> bool:
    return (folder / SWEEP_JSON).is_file()


def _classed_rows(runs: Mapping[str, Path], sweep: str) -> tuple[list[dict[str, Any]], list]:
    """Every run's rows tagged with the run and, as that run's sweep.json gives them, the
    point's class, distance bin and place (positions) or the bowl's diameter (sizes); and
    every run's training placements."""
    rows: list[dict[str, Any]] = []
    placements: list = []
    for run, folder in runs.items():
        summary = load_sweep(folder)
        if summary["sweep"] != sweep:
            raise ValueError(f"{folder}: a {summary['sweep']} sweep, not a {sweep} sweep")
        points = {point["name"]: point for point in summary.get("points", [])}
        diameters_m = {size["name"]: size["top_diameter_m"] for size in summary.get("sizes", [])}
        placements += summary.get("training_placements_xy_m", [])
        for row in tag_run(load_run(folder), run):
            point = points.get(row[contract.SCENE_KEY_POSITION], {})
            rows.append(
                {
                    **row,
                    "region": point.get("region"),
                    "bin": point.get("bin"),
                    "xy_m": point.get("xy_m"),
                    "top_diameter_m": diameters_m.get(row[contract.SCENE_KEY_BOWL]),
                }
            )
    return rows, placements


def _entries_by(
    rows: list[dict[str, Any]], field: str, names: list[str], methods: list[str], bootstrap
) -> dict[str, dict[str, Any] | None]:
    entries = {}
    for name in names:
        selected = [row for row in rows if row[field] == name]
        entries[name] = group_entry(selected, methods, bootstrap) if selected else None
    return entries


def _lowest_point(rows: list[dict[str, Any]], method: str) -> float | None:
    """The lowest mean over a (run, point) of `rows` for `method`."""
    scores: dict[tuple[str, str], list[float]] = {}
    for row in rows:
        if row["method"] == method:
            point = (row[RUN_FIELD], row[contract.SCENE_KEY_POSITION])
            scores.setdefault(point, []).append(row["score"])
    return min((sum(s) / len(s) for s in scores.values()), default=None)


def summarize_position_runs(
    rows: list[dict[str, Any]], placements: list, bootstrap: BootstrapConfig
) -> dict[str, Any]:
    """Goal figures and success per distance bin over the runs, and each point's mean."""
    methods = sorted({row["method"] for row in rows})
    runs = list(dict.fromkeys(row[RUN_FIELD] for row in rows))
    goal = _entries_by(rows, "region", list(REGIONS), methods, bootstrap)
    for region, entry in goal.items():
        if entry is not None:
            in_region = [row for row in rows if row["region"] == region]
            entry["lowest"] = {m: _lowest_point(in_region, m) for m in methods}
            entry["points"] = len(
                {(row[RUN_FIELD], row[contract.SCENE_KEY_POSITION]) for row in in_region}
            )
    points = []
    for name in dict.fromkeys(row[contract.SCENE_KEY_POSITION] for row in rows):
        at_point = [row for row in rows if row[contract.SCENE_KEY_POSITION] == name]
        means = group_entry(at_point, methods, bootstrap)["means"]
        points.append(
            {
                "name": name,
                "xy_m": at_point[0]["xy_m"],
                "means": {m: None if means[m] is None else means[m]["mean"] for m in methods},
            }
        )
    return {
        "sweep": "positions",
        "methods": methods,
        "runs": runs,
        "trials": len(rows),
        "bootstrap": asdict(bootstrap),
        "region_definition": REGION_DEFINITION,
        "training_placements_xy_m": placements,
        "goal": goal,
        "success_by_distance": _entries_by(rows, "bin", distance_bins(), methods, bootstrap),
        "points": points,
    }


def summarize_size_runs(rows: list[dict[str, Any]], bootstrap: BootstrapConfig) -> dict[str, Any]:
    """Success per bowl size over the runs."""
    methods = sorted({row["method"] for row in rows})
    diameters_m = {row[contract.SCENE_KEY_BOWL]: row["top_diameter_m"] for row in rows}
    names = sorted(diameters_m, key=lambda name: diameters_m[name] or 0.0)
    return {
        "sweep": "bowl-size",
        "methods": methods,
        "runs": list(dict.fromkeys(row[RUN_FIELD] for row in rows)),
        "trials": len(rows),
        "bootstrap": asdict(bootstrap),
        "top_diameters_m": diameters_m,
        "sizes": _entries_by(rows, contract.SCENE_KEY_BOWL, names, methods, bootstrap),
    }


def _difference(entry: dict[str, Any] | None) -> str:
    return "–" if entry is None else format_interval(entry["avil_minus_baseline"])


def _mean_cell(entry: dict[str, Any] | None, method: str) -> str:
    return "–" if entry is None else format_interval(entry["means"][method])


def _intervals_chart(
    entries: Mapping[str, dict[str, Any] | None], methods: list[str]
) -> tuple[dict[str, list[float | None]], dict[str, list[tuple[float, float] | None]]]:
    """Per method the means and (low, high) over `entries`, for `plot_line_chart`."""
    series: dict[str, list[float | None]] = {m: [] for m in methods}
    bounds: dict[str, list[tuple[float, float] | None]] = {m: [] for m in methods}
    for entry in entries.values():
        for method in methods:
            interval = None if entry is None else entry["means"][method]
            series[method].append(None if interval is None else interval["mean"])
            bounds[method].append(None if interval is None else (interval["low"], interval["high"]))
    return series, bounds


def _positions_markdown(summary: dict[str, Any]) -> list[str]:
    methods = summary["methods"]
    runs = summary["runs"]
    lines = ["# Positions sweep over trainings", ""]
    definition = REGION_DEFINITION[0].upper() + REGION_DEFINITION[1:]
    confidence_pct = summary["bootstrap"]["confidence"] * 100
    lines += [
        f"Runs: {', '.join(runs)}; {summary['trials']} trials. {definition}, each run against "
        "its own training placements. Each cell is the mean over the runs of the run's mean "
        f"over its trials in the class, with its {confidence_pct:g} % two-level bootstrap "
        "interval (runs, then trials).",
    ]
    lines += [""]
    lines += [f"![{m}]({heat_map_png(m)})" for m in methods] + [""]
    lines += [f"![success against distance]({DISTANCE_CURVE_PNG})", ""]
    header = ["region", "points (run × point)", *methods, "AVIL − baseline", "lowest point"]
    body = []
    for region, entry in summary["goal"].items():
        lowest = (
            "–" if entry is None else ", ".join(f"{m} {entry['lowest'][m]:.2f}" for m in methods)
        )
        points = "0" if entry is None else str(entry["points"])
        cells = [_mean_cell(entry, m) for m in methods]
        body.append([region, points, *cells, _difference(entry), lowest])
    lines += markdown_table(header, body)
    lines += ["## Success against distance to the nearest training placement", ""]
    body = [
        [label, *(_mean_cell(entry, m) for m in methods), _difference(entry)]
        for label, entry in summary["success_by_distance"].items()
    ]
    return lines + markdown_table(["distance", *methods, "AVIL − baseline"], body)


def _sizes_markdown(summary: dict[str, Any]) -> list[str]:
    methods = summary["methods"]
    lines = ["# Bowl-size sweep over trainings", ""]
    lines += [f"Runs: {', '.join(summary['runs'])}; {summary['trials']} trials.", ""]
    lines += [f"![success against diameter]({BOWL_SIZE_PNG})", ""]
    diameters_m = summary["top_diameters_m"]
    body = [
        [
            name,
            f"{diameters_m[name] * 100:g}",
            *(_mean_cell(entry, m) for m in methods),
            _difference(entry),
        ]
        for name, entry in summary["sizes"].items()
    ]
    header = ["bowl", "top diameter (cm)", *methods, "AVIL − baseline"]
    return lines + markdown_table(header, body)


def combine_sweeps(
    runs: Mapping[str, Path], output: Path, bootstrap: BootstrapConfig | None = None
) -> dict[str, Any]:
    """Write one sweep report (sweep.md, sweep.json, PNGs) into `output` over the sweep
    folders `runs` (by run name), all of one kind; return its summary."""
    bootstrap = bootstrap or BootstrapConfig()
    kinds = {load_sweep(folder)["sweep"] for folder in runs.values()}
    if len(kinds) > 1:
        raise ValueError(f"the sweeps are of different kinds ({', '.join(sorted(kinds))})")
    sweep = kinds.pop()
    rows, placements = _classed_rows(runs, sweep)
    output.mkdir(parents=True, exist_ok=True)
    if sweep == "positions":
        summary = summarize_position_runs(rows, placements, bootstrap)
        for method in summary["methods"]:
            plot_heat_map(summary, method, output / heat_map_png(method))
        series, bounds = _intervals_chart(summary["success_by_distance"], summary["methods"])
        plot_line_chart(
            output / DISTANCE_CURVE_PNG,
            "Success against distance to the nearest training bowl",
            "distance to the nearest training placement",
            distance_bins(),
            series,
            intervals=bounds,
        )
        markdown = _positions_markdown(summary)
    else:
        summary = summarize_size_runs(rows, bootstrap)
        series, bounds = _intervals_chart(summary["sizes"], summary["methods"])
        plot_line_chart(
            output / BOWL_SIZE_PNG,
            "Success against bowl size",
            "top diameter (cm)",
            [summary["top_diameters_m"][name] * 100 for name in summary["sizes"]],
            series,
            intervals=bounds,
        )
        markdown = _sizes_markdown(summary)
    (output / SWEEP_JSON).write_text(json.dumps(summary, indent=2))
    (output / SWEEP_MD).write_text("\n".join(markdown))
    return summary
