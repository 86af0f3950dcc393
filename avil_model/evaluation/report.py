"""The evaluation report: the paper's comparisons as Markdown, JSON and bar charts.

Means follow the paper: per bowl averaged over foods and positions, per food over bowls
and positions, per position over bowls and foods (all without distractors), and the
distractor test (TG bowl at P1) per food without and with distractors. Groups the model
never saw in training are zero-shot; the charts set them right of a dashed red line, as the
paper's figures do.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from avil_model.evaluation.grid import DISTRACTOR_TEST_BOWL, DISTRACTOR_TEST_POSITION
from collector.recording import contract

PAPER_RATIOS: dict[str, dict[str, str]] = {
    "bowl": {"TG": "2.5", "PS": "1.8", "PM": "2.1", "PL": "2.2"},
    "food": {"granular": "1.7", "semi-solid": "1.3", "liquid": "baseline ineffective"},
    "position": {"P1": "1.9", "P2": "baseline fails (rim)", "P3": "1.5"},
}
"""AVIL / baseline success ratios as the seed paper's text states them (real UR5e)."""

_GROUP_KEYS = contract.CONDITION_KEYS


def _mean(rows: Iterable[dict[str, Any]]) -> float | None:
    scores = [row["score"] for row in rows]
    return sum(scores) / len(scores) if scores else None


def _ratio(avil: float | None, baseline: float | None) -> float | None:
    if avil is None or baseline is None or baseline == 0:
        return None
    return avil / baseline


def summarize(rows: list[dict[str, Any]], trained: dict[str, list[str]]) -> dict[str, Any]:
    """Mean scores per group and method, ratios, zero-shot flags, distractor comparison."""
    clear = [row for row in rows if not row["distractors"]]
    methods = sorted({row["method"] for row in rows})
    groups: dict[str, list[dict[str, Any]]] = {}
    for key in _GROUP_KEYS:
        names = list(dict.fromkeys(row[key] for row in clear))
        entries = []
        for name in names:
            means = {
                method: _mean(r for r in clear if r[key] == name and r["method"] == method)
                for method in methods
            }
            entries.append(
                {
                    "name": name,
                    "means": means,
                    "trials": sum(1 for r in clear if r[key] == name) // max(len(methods), 1),
                    "ratio": _ratio(means.get("avil"), means.get("baseline")),
                    "paper_ratio": PAPER_RATIOS[key].get(name),
                    "zero_shot": bool(trained.get(key)) and name not in trained[key],
                }
            )
        groups[key] = sorted(entries, key=lambda entry: entry["zero_shot"])
    distractor_rows = [
        row
        for row in rows
        if row["bowl"] == DISTRACTOR_TEST_BOWL and row["position"] == DISTRACTOR_TEST_POSITION
    ]
    distractors = [
        {
            "food": food,
            "means": {
                method: {
                    scene: _mean(
                        r
                        for r in distractor_rows
                        if r["food"] == food and r["method"] == method and r["distractors"] is flag
                    )
                    for scene, flag in (("without", False), ("with", True))
                }
                for method in methods
            },
        }
        for food in dict.fromkeys(row["food"] for row in distractor_rows if row["distractors"])
    ]
    return {
        "methods": methods,
        "trials": len(rows),
        "mean_score": {
            method: _mean(r for r in clear if r["method"] == method) for method in methods
        },
        "groups": groups,
        "distractors": distractors,
        "trained_conditions": trained,
    }


def _format(value: float | None) -> str:
    return "–" if value is None else f"{value:.2f}"


def write_markdown(summary: dict[str, Any], path: Path, notes: list[str]) -> None:
    methods = summary["methods"]
    lines = ["# AVIL vs baseline in simulation", ""]
    lines += [f"- {note}" for note in notes] + [""]
    overall = ", ".join(f"{m} {_format(summary['mean_score'][m])}" for m in methods)
    lines += [f"Mean success over the grid without distractors: {overall}.", ""]
    for key in _GROUP_KEYS:
        header = ["", *methods, "AVIL / baseline", "paper's ratio"]
        lines += [f"## Per {key}", "", "| " + " | ".join(header) + " |"]
        lines += ["|" + "---|" * len(header)]
        for entry in summary["groups"][key]:
            label = entry["name"] + (" (zero-shot)" if entry["zero_shot"] else "")
            cells = [label, *(_format(entry["means"].get(m)) for m in methods)]
            cells += [_format(entry["ratio"]), entry["paper_ratio"] or "–"]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    if summary["distractors"]:
        lines += [f"## Distractors ({DISTRACTOR_TEST_BOWL} at {DISTRACTOR_TEST_POSITION})", ""]
        header = ["food", *(f"{m} {scene}" for m in methods for scene in ("without", "with"))]
        lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for entry in summary["distractors"]:
            cells = [entry["food"]]
            cells += [_format(entry["means"][m][s]) for m in methods for s in ("without", "with")]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    path.write_text("\n".join(lines))


def _bar_chart(
    path: Path, title: str, labels: list[str], series: dict[str, list[float]], seen: int
) -> Path:
    """Grouped bars, one group per label; a dashed red line after the first `seen` groups
    when the rest are zero-shot."""
    figure, axes = plt.subplots(figsize=(6, 3.6))
    width = 0.8 / max(len(series), 1)
    for offset, (name, values) in enumerate(series.items()):
        shift = (offset - (len(series) - 1) / 2) * width
        axes.bar([index + shift for index in range(len(labels))], values, width, label=name)
    if 0 < seen < len(labels):
        axes.axvline(seen - 0.5, color="red", linestyle="--", label="zero-shot →")
    axes.set_xticks(range(len(labels)), labels)
    axes.set_ylim(0, 1.05)
    axes.set_ylabel("success metric")
    axes.set_title(title)
    axes.legend(loc="upper right", fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path


def plot_groups(summary: dict[str, Any], folder: Path) -> list[Path]:
    """One bar chart per comparison, zero-shot groups right of a dashed red line."""
    methods = summary["methods"]
    paths = []
    for key in _GROUP_KEYS:
        entries = summary["groups"][key]
        series = {m: [entry["means"].get(m) or 0.0 for entry in entries] for m in methods}
        paths.append(
            _bar_chart(
                folder / f"success_per_{key}.png",
                f"AVIL vs baseline per {key}",
                [entry["name"] for entry in entries],
                series,
                seen=sum(1 for entry in entries if not entry["zero_shot"]),
            )
        )
    entries = summary["distractors"]
    if entries:
        series = {
            f"{m}, {scene} distractors": [entry["means"][m][scene] or 0.0 for entry in entries]
            for m in methods
            for scene in ("without", "with")
        }
        paths.append(
            _bar_chart(
                folder / "success_distractors.png",
                f"Distractors, {DISTRACTOR_TEST_BOWL} at {DISTRACTOR_TEST_POSITION}",
                [entry["food"] for entry in entries],
                series,
                seen=len(entries),
            )
        )
    return paths


def write_report(
    rows: list[dict[str, Any]], trained: dict[str, list[str]], folder: Path, notes: list[str]
) -> dict[str, Any]:
    """Write report.md, report.json and the charts into `folder`; return the summary."""
    summary = summarize(rows, trained)
    (folder / "report.json").write_text(json.dumps(summary, indent=2))
    write_markdown(summary, folder / "report.md", notes)
    summary["charts"] = [path.name for path in plot_groups(summary, folder)]
    return summary
