"""Run the evaluation grid in parallel worker processes, resumably.

Each finished trial is appended to `results.jsonl` in the output folder (flushed and synced)
before the next one is reported, so an interrupted evaluation resumes where it stopped:
trials whose key is already there are not run again.
"""

from __future__ import annotations

import json
import multiprocessing
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from avil_model.evaluation.baseline import BaselinePolicy, SimBowlDetector
from avil_model.evaluation.compatibility import require_matching_camera
from avil_model.evaluation.grid import GridSpec, Trial, build_grid
from avil_model.evaluation.rollout import Policy, RolloutConfig, TrialResult, run_rollout
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation

RESULTS_FILE = "results.jsonl"


@dataclass(frozen=True)
class EvaluationConfig:
    """What to evaluate and where the results go."""

    output: Path  # folder for results.jsonl, the report and its charts
    checkpoint: Path | None = None  # the AVIL run's checkpoint folder; None: baseline only
    grid: GridSpec = field(default_factory=GridSpec)
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    workers: int = 2  # worker processes, one trial at a time each
    rollout_strips: int = 0  # image strips of this many trials per method, in rollouts/


def completed_results(output: Path) -> dict[str, dict[str, Any]]:
    """Results already in the output folder, by trial key (a torn last line is ignored)."""
    path = output / RESULTS_FILE
    results: dict[str, dict[str, Any]] = {}
    if not path.exists():
        return results
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        results[row["key"]] = row
    return results


STRIPS_FOLDER = "rollouts"

_worker_policies: dict[str, Policy] = {}
_worker_rollout: RolloutConfig | None = None
_worker_strips: dict[str, Path] = {}  # trial key -> where its image strip goes


def _init_worker(
    checkpoint: str | None, rollout: RolloutConfig, strips: dict[str, Path] | None = None
) -> None:
    """Load the AVIL policy once per worker process (one torch thread each)."""
    import torch

    global _worker_rollout
    torch.set_num_threads(1)
    _worker_rollout = rollout
    _worker_strips.update(strips or {})
    if checkpoint is not None:
        from avil_model.evaluation.avil_rollout_policy import AvilRolloutPolicy

        _worker_policies["avil"] = AvilRolloutPolicy.from_checkpoint(Path(checkpoint))


def _policy_for(method: str, station: SimStation) -> Policy:
    if method == "baseline":
        return BaselinePolicy(SimBowlDetector(station))
    return _worker_policies[method]


def run_trial(trial: Trial) -> dict[str, Any]:
    """Run one trial in this process, on a fresh simulated station, and return its row."""
    rollout = _worker_rollout or RolloutConfig()
    scene = build_scene(
        SceneConfig(
            bowl=trial.bowl,
            food=trial.food,
            position=trial.position,
            distractors=trial.distractors,
            seed=trial.seed,
            bowl_fixed=trial.bowl_fixed,
        )
    )
    with SimStation(FeedingSim(scene), rollout.camera_hz) as station:
        result: TrialResult = run_rollout(
            station, _policy_for(trial.method, station), rollout, _worker_strips.get(trial.key)
        )
    return {"key": trial.key, **trial.to_dict(), **result.to_dict()}


def strip_paths(config: EvaluationConfig, trials: list[Trial]) -> dict[str, Path]:
    """Where the image strips of the first `rollout_strips` trials of each method go."""
    paths: dict[str, Path] = {}
    for method in config.grid.methods:
        of_method = [trial for trial in trials if trial.method == method]
        for trial in of_method[: config.rollout_strips]:
            name = trial.key.replace("/", "_")
            paths[trial.key] = config.output / STRIPS_FOLDER / f"{name}.png"
    return paths


def _rows(
    config: EvaluationConfig, pending: list[Trial], strips: dict[str, Path]
) -> Iterator[dict[str, Any]]:
    checkpoint = None if config.checkpoint is None else str(config.checkpoint)
    if config.workers <= 1:
        _init_worker(checkpoint, config.rollout, strips)
        yield from map(run_trial, pending)
        return
    context = multiprocessing.get_context("spawn")
    with context.Pool(
        config.workers, initializer=_init_worker, initargs=(checkpoint, config.rollout, strips)
    ) as pool:
        yield from pool.imap_unordered(run_trial, pending)


def run_evaluation(config: EvaluationConfig) -> list[dict[str, Any]]:
    """Run every trial of the grid not yet in the output folder; return all result rows."""
    require_matching_camera(config.checkpoint, config.rollout)
    if "avil" in config.grid.methods and config.checkpoint is None:
        raise ValueError("evaluating avil needs a checkpoint; or evaluate the baseline alone")
    if config.workers < 1:
        raise ValueError(f"workers must be at least 1, got {config.workers}")
    config.output.mkdir(parents=True, exist_ok=True)
    trials = build_grid(config.grid)
    done = completed_results(config.output)
    pending = [trial for trial in trials if trial.key not in done]
    with (
        open(config.output / RESULTS_FILE, "a") as results_file,
        tqdm(total=len(trials), initial=len(trials) - len(pending), desc="trials") as progress,
    ):
        for row in _rows(config, pending, strip_paths(config, trials)):
            results_file.write(json.dumps(row) + "\n")
            results_file.flush()
            os.fsync(results_file.fileno())
            done[row["key"]] = row
            progress.update()
    return [done[trial.key] for trial in trials]
