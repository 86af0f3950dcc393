"""Result rows from several evaluations, each tagged with its run, over the trials they share.

A run is one training evaluated once: one `avil-eval` output folder. Rows carry the run's
name in `RUN_FIELD`. Runs are comparable trial by trial only where their grids agree, so
`shared_trials` keeps the trial keys (method, bowl, food, position, scene, trial index)
present in every run and says in one line how many it leaves out.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from avil_model.evaluation.runner import RESULTS_FILE, completed_results
from collector.recording import contract

RUN_FIELD = "run"
REPORT_FILE = "report.json"


def tag_run(rows: list[dict[str, Any]], run: str) -> list[dict[str, Any]]:
    """The rows, each with its run's name."""
    return [{**row, RUN_FIELD: run} for row in rows]


def load_run(folder: Path) -> list[dict[str, Any]]:
    """The result rows of one evaluation folder; a one-line error when it has none."""
    if not (folder / RESULTS_FILE).is_file():
        raise ValueError(f"{folder}: no {RESULTS_FILE}; give a folder avil-eval wrote")
    rows = list(completed_results(folder).values())
    if not rows:
        raise ValueError(f"{folder / RESULTS_FILE}: no trial results in it")
    return rows


def load_trained_conditions(folder: Path) -> dict[str, list[Any]]:
    """The training conditions recorded in the folder's report.json; none without one."""
    path = folder / REPORT_FILE
    if not path.is_file():
        return {}
    return json.loads(path.read_text()).get("trained_conditions", {})


def union_conditions(conditions: list[dict[str, list[Any]]]) -> dict[str, list[Any]]:
    """Per condition key, every name some run trained on (zero-shot means no run saw it),
    and every run's training bowl placements."""
    merged: dict[str, list[Any]] = {}
    for trained in conditions:
        for key, values in trained.items():
            if key == contract.SCENE_KEY_PLACED_BOWL_XY:
                merged[key] = [*merged.get(key, []), *values]
            else:
                merged[key] = list(dict.fromkeys([*merged.get(key, []), *values]))
    return merged


def load_runs(folders: Mapping[str, Path]) -> list[dict[str, Any]]:
    """The rows of every folder, tagged with the folder's run name."""
    return [row for run, folder in folders.items() for row in tag_run(load_run(folder), run)]


def shared_trials(rows: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], str | None]:
    """The rows whose trial key every run has, and a one-line note on those left out."""
    runs = list(dict.fromkeys(row[RUN_FIELD] for row in rows))
    keys_by_run = {run: {row["key"] for row in rows if row[RUN_FIELD] == run} for run in runs}
    shared = set.intersection(*keys_by_run.values()) if keys_by_run else set()
    kept = [row for row in rows if row["key"] in shared]
    if len(kept) == len(rows):
        return kept, None
    counts = ", ".join(
        f"{run} {len(keys - shared)}" for run, keys in keys_by_run.items() if keys - shared
    )
    return kept, (
        f"The runs' grids differ: {len(rows) - len(kept)} trials not in every run are left out "
        f"({counts}); the report covers the {len(shared)} trial keys every run has."
    )
