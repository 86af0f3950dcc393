"""Run the evaluation grid in parallel workers (local processes or a Ray cluster), resumably.

Each finished trial is appended to `results.jsonl` in the output folder (flushed and synced)
before the next one is reported, so an interrupted evaluation resumes where it stopped:
trials whose key is already there are not run again. Workers need no access to the output
folder or the checkpoint folder: the checkpoint's files go to them as bytes
(`ShippedCheckpoint`), and each trial's image strip comes back as bytes. A policy given by
import path (`PolicyFactory`) is made by its factory in each worker.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from avil_model.evaluation.baseline import BaselinePolicy, SimBowlDetector
from avil_model.evaluation.compatibility import require_matching_camera
from avil_model.evaluation.grid import METHODS, GridSpec, Trial, build_grid
from avil_model.evaluation.policy_factory import PolicyFactory
from avil_model.evaluation.rollout import Policy, RolloutConfig, run_rollout
from avil_model.evaluation.shipped_checkpoint import ShippedCheckpoint
from collector.executor import ExecutorConfig, WorkerSetup, start_executor, write_returned_file
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.station import SimStation
from collector.station.trial import TrialResult

RESULTS_FILE = "results.jsonl"


@dataclass(frozen=True)
class EvaluationConfig:
    """What to evaluate and where the results go."""

    output: Path  # folder for results.jsonl, the report and its charts
    checkpoint: Path | None = None  # the AVIL run's checkpoint folder; None: baseline only
    grid: GridSpec = field(default_factory=GridSpec)
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    workers: int = 2  # local worker processes, one trial at a time each
    ray_address: str | None = None  # "auto" or HOST:PORT: run the trials on that Ray cluster
    rollout_strips: int = 0  # image strips of this many trials per method, in rollouts/
    policies: dict[str, PolicyFactory] = field(default_factory=dict)  # method -> its factory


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
_worker_strips: dict[str, str] = {}  # trial key -> file name of its image strip


@dataclass(frozen=True)
class TrialOutput:
    """What a worker returns for one trial: its results row, and its image strip's PNG
    bytes when the trial has one."""

    row: dict[str, Any]
    strip_png: bytes | None = None


def _init_worker(
    checkpoint: ShippedCheckpoint | None,
    rollout: RolloutConfig,
    strips: dict[str, str],
    policies: dict[str, PolicyFactory],
) -> None:
    """Load the AVIL policy and the policies given by import path once per worker process
    (one torch thread each)."""
    import torch

    global _worker_rollout
    torch.set_num_threads(1)
    _worker_rollout = rollout
    _worker_strips.clear()
    _worker_strips.update(strips)
    _worker_policies.clear()
    if checkpoint is not None:
        _worker_policies["avil"] = checkpoint.load_policy()
    for method, factory in policies.items():
        _worker_policies[method] = factory.load()


def _policy_for(method: str, station: SimStation) -> Policy:
    if method == "baseline":
        return BaselinePolicy(SimBowlDetector(station))
    return _worker_policies[method]


def run_trial(trial: Trial) -> TrialOutput:
    """Run one trial in this process, on a fresh simulated station; its strip, if it has
    one, is drawn in a scratch folder and returned as bytes."""
    rollout = _worker_rollout or RolloutConfig()
    scene = build_scene(trial.scene_config())
    strip_name = _worker_strips.get(trial.key)
    with tempfile.TemporaryDirectory(prefix="avil-strip-") as scratch:
        strip_path = None if strip_name is None else Path(scratch) / strip_name
        with SimStation(FeedingSim(scene), rollout.camera_hz) as station:
            result: TrialResult = run_rollout(
                station, _policy_for(trial.method, station), rollout, strip_path
            )
        strip_png = None if strip_path is None else strip_path.read_bytes()
    return TrialOutput({"key": trial.key, **trial.to_dict(), **result.to_dict()}, strip_png)


def strip_paths(config: EvaluationConfig, trials: list[Trial]) -> dict[str, Path]:
    """Where the image strips of the first `rollout_strips` trials of each method go."""
    paths: dict[str, Path] = {}
    for method in config.grid.methods:
        of_method = [trial for trial in trials if trial.method == method]
        for trial in of_method[: config.rollout_strips]:
            name = trial.key.replace("/", "_")
            paths[trial.key] = config.output / STRIPS_FOLDER / f"{name}.png"
    return paths


def _cut_torn_line(path: Path) -> None:
    """Drop a last line that a kill left without its newline, so appended rows start on a
    line of their own (`completed_results` ignores the torn line already)."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as file:
            file.truncate(data.rfind(b"\n") + 1)
            os.fsync(file.fileno())


def run_evaluation(config: EvaluationConfig) -> list[dict[str, Any]]:
    """Run every trial of the grid not yet in the output folder; return all result rows."""
    require_matching_camera(config.checkpoint, config.rollout)
    if "avil" in config.grid.methods and config.checkpoint is None:
        raise ValueError("evaluating avil needs a checkpoint; or evaluate the baseline alone")
    valid = [*METHODS, *config.policies]
    for method in config.grid.methods:
        if method not in valid:
            raise ValueError(f"unknown method {method!r}; valid: {', '.join(valid)}")
    executor_config = ExecutorConfig(config.workers, config.ray_address)
    config.output.mkdir(parents=True, exist_ok=True)
    trials = build_grid(config.grid)
    done = completed_results(config.output)
    pending = [trial for trial in trials if trial.key not in done]
    strips = strip_paths(config, trials)
    _cut_torn_line(config.output / RESULTS_FILE)
    if pending:
        _run_trials(config, executor_config, pending, strips, done, len(trials))
    return [done[trial.key] for trial in trials]


def _run_trials(
    config: EvaluationConfig,
    executor_config: ExecutorConfig,
    pending: list[Trial],
    strips: dict[str, Path],
    done: dict[str, dict[str, Any]],
    total: int,
) -> None:
    """Run the pending trials on the executor, storing each row (and strip) as it comes."""
    checkpoint = None if config.checkpoint is None else ShippedCheckpoint.read(config.checkpoint)
    strip_names = {key: path.name for key, path in strips.items()}
    methods = config.grid.methods
    policies = {method: f for method, f in config.policies.items() if method in methods}
    setup = WorkerSetup(_init_worker, (checkpoint, config.rollout, strip_names, policies))
    with (
        start_executor(executor_config, setup) as executor,
        open(config.output / RESULTS_FILE, "a") as results_file,
        tqdm(total=total, initial=total - len(pending), desc="trials") as progress,
    ):
        for output in executor.map_unordered(run_trial, pending):
            row = output.row
            if output.strip_png is not None:
                write_returned_file(strips[row["key"]], output.strip_png)
            results_file.write(json.dumps(row) + "\n")
            results_file.flush()
            os.fsync(results_file.fileno())
            done[row["key"]] = row
            progress.update()
