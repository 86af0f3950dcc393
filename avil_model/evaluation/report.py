"""The evaluation report over one or more runs: Markdown, JSON and bar charts with intervals.

Means follow the paper: per bowl averaged over foods and positions, per food over bowls
and positions, per position over bowls and foods (all without distractors), and the
distractor test (TG bowl at P1) per food without and with distractors. Each row carries its
run (one training's evaluation); every mean comes with its 95 % two-level bootstrap interval
over runs and trials (`intervals`), the AVIL − baseline difference is paired by scene within
a run, the distractor effect (with − without) by trial within a run, and the spread between
runs is the lowest and highest per-run mean. Runs whose grids differ are compared on the
trial keys they share (`runs.shared_trials`). Groups the model never saw in training are
zero-shot; the charts set them right of a dashed red line, as the paper's figures do.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from avil_model.evaluation.grid import DISTRACTOR_TEST_BOWL, DISTRACTOR_TEST_POSITION
from avil_model.evaluation.intervals import BootstrapConfig, hierarchical_interval, run_spread
from avil_model.evaluation.runs import REPORT_FILE, RUN_FIELD, shared_trials
from collector.recording import contract
from collector.sim.conditions import BOWLS, FOODS, POSITIONS_M

PAPER_RATIOS: dict[str, dict[str, str]] = {
    "bowl": {"TG": "2.5", "PS": "1.8", "PM": "2.1", "PL": "2.2"},
    "food": {"granular": "1.7", "semi-solid": "1.3", "liquid": "baseline ineffective"},
    "position": {"P1": "1.9", "P2": "baseline fails (rim)", "P3": "1.5"},
}
"""AVIL / baseline success ratios as the seed paper's text states them (real UR5e)."""

_GROUP_KEYS = contract.CONDITION_KEYS
# Groups list the paper's conditions in the paper's order, then a condition file's in the
# order the rows first show them (rows arrive as the workers finish their trials).
_PAPER_ORDER: dict[str, tuple[str, ...]] = dict(
    zip(_GROUP_KEYS, (tuple(BOWLS), tuple(FOODS), tuple(POSITIONS_M)), strict=True)
)
_SCENE_FIELDS = ("bowl", "food", "position", "distractors", "trial_index", "seed")
"""What makes two trials of one run the same scene, whatever their method."""
_DISTRACTOR_SCENES = (("without", False), ("with", True))
Row = dict[str, Any]


def _scores_by_run(rows: Iterable[Row]) -> list[list[float]]:
    by_run: dict[str, list[float]] = {}
    for row in rows:
        by_run.setdefault(row[RUN_FIELD], []).append(row["score"])
    return list(by_run.values())


def _differences_by_run(
    first: Iterable[Row], second: Iterable[Row], scene_fields: tuple[str, ...]
) -> list[list[float]]:
    """Per run, first − second on every scene both have."""
    second_scores = {
        (row[RUN_FIELD], *(row[name] for name in scene_fields)): row["score"] for row in second
    }
    by_run: dict[str, list[float]] = {}
    for row in first:
        scene = (row[RUN_FIELD], *(row[name] for name in scene_fields))
        if scene in second_scores:
            by_run.setdefault(row[RUN_FIELD], []).append(row["score"] - second_scores[scene])
    return list(by_run.values())


def _interval(samples_by_run: list[list[float]], bootstrap: BootstrapConfig) -> dict | None:
    if not samples_by_run:
        return None
    return asdict(hierarchical_interval(samples_by_run, bootstrap))


def _spread(samples_by_run: list[list[float]]) -> dict | None:
    spread = run_spread(samples_by_run) if samples_by_run else None
    return None if spread is None else asdict(spread)


def group_entry(rows: list[Row], methods: list[str], bootstrap: BootstrapConfig) -> dict[str, Any]:
    """Means with intervals, the paired AVIL − baseline difference, the spread between runs,
    over `rows` of one group (rows tagged with their run)."""
    of_method = {method: [row for row in rows if row["method"] == method] for method in methods}
    difference = None
    if "avil" in of_method and "baseline" in of_method:
        differences = _differences_by_run(of_method["avil"], of_method["baseline"], _SCENE_FIELDS)
        difference = _interval(differences, bootstrap)
    return {
        "means": {m: _interval(_scores_by_run(of_method[m]), bootstrap) for m in methods},
        "avil_minus_baseline": difference,
        "spread": {m: _spread(_scores_by_run(of_method[m])) for m in methods},
        "runs": len({row[RUN_FIELD] for row in rows}),
        "trials": {m: len(of_method[m]) for m in methods},
    }


def _ratio(avil: dict | None, baseline: dict | None) -> float | None:
    if avil is None or baseline is None or baseline["mean"] == 0:
        return None
    return avil["mean"] / baseline["mean"]


def _distractor_entries(
    rows: list[Row], methods: list[str], bootstrap: BootstrapConfig
) -> list[dict[str, Any]]:
    """Per food and method at the distractor scene: without, with, and with − without."""
    scene_rows = [
        row
        for row in rows
        if row["bowl"] == DISTRACTOR_TEST_BOWL and row["position"] == DISTRACTOR_TEST_POSITION
    ]
    pairing = tuple(name for name in _SCENE_FIELDS if name != "distractors")
    entries = []
    for food in dict.fromkeys(row["food"] for row in scene_rows if row["distractors"]):
        scenes: dict[str, dict[str, dict | None]] = {}
        for method in methods:
            split = {
                scene: [
                    row
                    for row in scene_rows
                    if row["food"] == food
                    and row["method"] == method
                    and row["distractors"] is flag
                ]
                for scene, flag in _DISTRACTOR_SCENES
            }
            scenes[method] = {
                scene: _interval(_scores_by_run(split[scene]), bootstrap) for scene in split
            }
            differences = _differences_by_run(split["with"], split["without"], pairing)
            scenes[method]["with_minus_without"] = _interval(differences, bootstrap)
        food_rows = [row for row in scene_rows if row["food"] == food]
        entries.append(
            {
                "food": food,
                "means": scenes,
                "runs": len({row[RUN_FIELD] for row in food_rows}),
                "trials": {m: sum(1 for r in food_rows if r["method"] == m) for m in methods},
            }
        )
    return entries


def summarize(
    rows: list[Row], trained: dict[str, list[str]], bootstrap: BootstrapConfig | None = None
) -> dict[str, Any]:
    """Means with intervals per group and method, paired differences, spreads, zero-shot
    flags and the distractor comparison, over the trial keys every run has."""
    bootstrap = bootstrap or BootstrapConfig()
    rows, grid_note = shared_trials(rows)
    clear = [row for row in rows if not row["distractors"]]
    methods = sorted({row["method"] for row in rows})
    groups: dict[str, list[dict[str, Any]]] = {}
    for key in _GROUP_KEYS:
        entries = []
        order = _PAPER_ORDER[key]
        names = dict.fromkeys(row[key] for row in clear)
        for name in sorted(names, key=lambda n: order.index(n) if n in order else len(order)):
            entry = group_entry([row for row in clear if row[key] == name], methods, bootstrap)
            entries.append(
                {
                    "name": name,
                    **entry,
                    "ratio": _ratio(entry["means"].get("avil"), entry["means"].get("baseline")),
                    "paper_ratio": PAPER_RATIOS[key].get(name),
                    "zero_shot": bool(trained.get(key)) and name not in trained[key],
                }
            )
        groups[key] = sorted(entries, key=lambda entry: entry["zero_shot"])
    return {
        "methods": methods,
        "runs": list(dict.fromkeys(row[RUN_FIELD] for row in rows)),
        "trials": len(rows),
        "bootstrap": asdict(bootstrap),
        "grid_note": grid_note,
        "overall": group_entry(clear, methods, bootstrap),
        "groups": groups,
        "distractors": _distractor_entries(rows, methods, bootstrap),
        "trained_conditions": trained,
    }


def format_interval(interval: dict | None) -> str:
    """`0.83 [0.74, 0.90]`, or – when there is nothing to estimate."""
    if interval is None:
        return "–"
    return f"{interval['mean']:.2f} [{interval['low']:.2f}, {interval['high']:.2f}]"


def _format_spread(spread: dict | None) -> str:
    return "–" if spread is None else f"{spread['min']:.2f}–{spread['max']:.2f}"


def _format(value: float | None) -> str:
    return "–" if value is None else f"{value:.2f}"


def _interval_note(summary: dict[str, Any]) -> str:
    bootstrap = summary["bootstrap"]
    runs = summary["runs"]
    level = f"{bootstrap['confidence'] * 100:g} % intervals"
    how = f"{bootstrap['resamples']} resamples, generator seed {bootstrap['seed']}"
    if len(runs) == 1:
        return (
            f"{level} are over the trials of the single run {runs[0]} only ({how}): "
            "they leave out how far another training would move each mean."
        )
    return (
        f"{level} resample the {len(runs)} runs ({', '.join(runs)}) and then each run's "
        f"trials ({how}); 'per run' is the lowest and highest per-run mean."
    )


def _trial_counts(entry: dict[str, Any], methods: list[str]) -> str:
    return " / ".join(str(entry["trials"][m]) for m in methods)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(cells) + " |" for cells in rows] + [""]


def write_markdown(summary: dict[str, Any], path: Path, notes: list[str]) -> None:
    methods = summary["methods"]
    several = len(summary["runs"]) > 1
    notes = [*notes, _interval_note(summary), *filter(None, [summary["grid_note"]])]
    lines = ["# AVIL vs baseline in simulation", ""]
    lines += [f"- {note}" for note in notes] + [""]
    overall = summary["overall"]
    means = ", ".join(f"{m} {format_interval(overall['means'][m])}" for m in methods)
    lines.append(f"Mean success over the grid without distractors: {means}.")
    if overall["avil_minus_baseline"] is not None:
        lines.append(
            f"AVIL − baseline, paired by scene: {format_interval(overall['avil_minus_baseline'])}."
        )
    if several:
        spreads = ", ".join(f"{m} {_format_spread(overall['spread'][m])}" for m in methods)
        lines.append(f"Per-run means: {spreads}.")
    trials = _trial_counts(overall, methods)
    runs = f"{overall['runs']} run" + ("s" if overall["runs"] != 1 else "")
    lines += [f"{runs}, {trials} trials ({' / '.join(methods)}).", ""]
    for key in _GROUP_KEYS:
        header = ["", *methods, "AVIL − baseline", "AVIL / baseline", "paper's ratio"]
        header += [f"{m} per run" for m in methods] if several else []
        header.append("trials")
        table = []
        for entry in summary["groups"][key]:
            cells = [entry["name"] + (" (zero-shot)" if entry["zero_shot"] else "")]
            cells += [format_interval(entry["means"][m]) for m in methods]
            cells += [format_interval(entry["avil_minus_baseline"]), _format(entry["ratio"])]
            cells.append(entry["paper_ratio"] or "–")
            cells += [_format_spread(entry["spread"][m]) for m in methods] if several else []
            cells.append(_trial_counts(entry, methods))
            table.append(cells)
        lines += [f"## Per {key}", "", *_table(header, table)]
    if summary["distractors"]:
        lines += [f"## Distractors ({DISTRACTOR_TEST_BOWL} at {DISTRACTOR_TEST_POSITION})", ""]
        columns = {"without": "without", "with": "with", "with_minus_without": "with − without"}
        header = ["food", *(f"{m} {label}" for m in methods for label in columns.values())]
        table = []
        for entry in summary["distractors"]:
            cells = [entry["food"]]
            cells += [format_interval(entry["means"][m][c]) for m in methods for c in columns]
            cells.append(_trial_counts(entry, methods))
            table.append(cells)
        lines += _table([*header, "trials"], table)
    path.write_text("\n".join(lines))


def bar_figure(
    title: str, labels: list[str], series: dict[str, list[dict | None]], seen: int
) -> Figure:
    """Grouped bars of the means, one group per label, whiskers at each interval; a dashed
    red line after the first `seen` groups when the rest are zero-shot."""
    figure, axes = plt.subplots(figsize=(6, 4))
    width = 0.8 / max(len(series), 1)
    for offset, (name, intervals) in enumerate(series.items()):
        shift = (offset - (len(series) - 1) / 2) * width
        heights = [0.0 if i is None else i["mean"] for i in intervals]
        below = [0.0 if i is None else i["mean"] - i["low"] for i in intervals]
        above = [0.0 if i is None else i["high"] - i["mean"] for i in intervals]
        positions = [index + shift for index in range(len(labels))]
        axes.bar(positions, heights, width, yerr=[below, above], capsize=3, label=name)
    if 0 < seen < len(labels):
        axes.axvline(seen - 0.5, color="red", linestyle="--", label="zero-shot →")
    axes.set_xticks(range(len(labels)), labels)
    axes.set_ylim(0, 1.1)  # room for the whiskers' caps at 1
    axes.set_ylabel("success metric, 95 % interval")
    axes.set_title(title)
    # below the axes, so that it hides no whisker
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=7)
    figure.tight_layout()
    return figure


def chart_figures(summary: dict[str, Any]) -> dict[str, Figure]:
    """One bar chart per comparison, by file name; zero-shot groups right of the line."""
    methods = summary["methods"]
    figures = {}
    for key in _GROUP_KEYS:
        entries = summary["groups"][key]
        figures[f"success_per_{key}.png"] = bar_figure(
            f"AVIL vs baseline per {key}",
            [entry["name"] for entry in entries],
            {m: [entry["means"][m] for entry in entries] for m in methods},
            seen=sum(1 for entry in entries if not entry["zero_shot"]),
        )
    entries = summary["distractors"]
    if entries:
        figures["success_distractors.png"] = bar_figure(
            f"Distractors, {DISTRACTOR_TEST_BOWL} at {DISTRACTOR_TEST_POSITION}",
            [entry["food"] for entry in entries],
            {
                f"{m}, {scene} distractors": [entry["means"][m][scene] for entry in entries]
                for m in methods
                for scene, _ in _DISTRACTOR_SCENES
            },
            seen=len(entries),
        )
    return figures


def plot_groups(summary: dict[str, Any], folder: Path) -> list[Path]:
    """Save every chart into `folder`; return their paths."""
    paths = []
    for name, figure in chart_figures(summary).items():
        figure.savefig(folder / name, dpi=120)
        plt.close(figure)
        paths.append(folder / name)
    return paths


def write_report(
    rows: list[Row],
    trained: dict[str, list[str]],
    folder: Path,
    notes: list[str],
    bootstrap: BootstrapConfig | None = None,
) -> dict[str, Any]:
    """Write report.md, report.json and the charts into `folder`; return the summary."""
    summary = summarize(rows, trained, bootstrap)
    folder.mkdir(parents=True, exist_ok=True)
    summary["charts"] = [path.name for path in plot_groups(summary, folder)]
    (folder / REPORT_FILE).write_text(json.dumps(summary, indent=2))
    write_markdown(summary, folder / "report.md", notes)
    return summary
