"""The whole pipeline in one call: expert demos → verified masks → training → evaluation,
once per seed, then one report over the seeds.

    pipeline/seed-N/recordings/   the paper's training set: TG bowl, granular food, P1–P3
                                  (or the bowl over a table region, `region`); with
                                  `recordings` set, that folder's demos instead (recorded on
                                  the teleop page, say), shared by every seed
    pipeline/seed-N/run/          the avil-train run folder (checkpoint, curves, attention maps)
    pipeline/seed-N/eval/         the avil-eval results, report and charts of this training
    pipeline/seed-N/pipeline.md   this seed's report with how long each step took
    pipeline/report.md            the report over every seed (`avil-eval --combine`), with
                                  report.json and the charts
    pipeline/pipeline.md          each seed's step timings, then the report over the seeds

A seed drives the demos, the training and the trial scenes, so each seed is one run of the
combined report. Labels come from the simulation's ground-truth boxes, pre-annotated and
then verified on evenly spaced frames up to `labeled_frames` (the paper labeled 1,304);
stage 1 trains on the verified frames only. Every step resumes: run it again after an
interruption.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, TypeVar

from avil_model.config import ConditionFilter, TrainConfig
from avil_model.evaluation.cli import combine, evaluate
from avil_model.evaluation.grid import GridSpec
from avil_model.evaluation.rollout import RolloutConfig
from avil_model.evaluation.runner import EvaluationConfig
from avil_model.training.train import train
from collector.expert.demos import SUMMARY_FILE, DemosConfig, make_demos
from collector.recording import contract
from collector.recording.reader import open_recording
from collector.sim.table_region import TableRegion
from labeler.preannotate import preannotate_from_ground_truth, verify_frames

_Result = TypeVar("_Result")
RECORD_FILE = "pipeline.json"
MARKDOWN_FILE = "pipeline.md"


@dataclass(frozen=True)
class PipelineConfig:
    """Sizes of each step; the defaults follow the paper where it says."""

    output: Path = Path("pipeline")
    episodes: int = 30  # expert demos over TG + granular at P1, P2, P3 (or over `region`)
    region: TableRegion | None = None  # demos with the bowl anywhere in this table region
    region_layout: str = DemosConfig.region_layout  # how the region's bowls are placed
    lattice_spacing_m: float = DemosConfig.lattice_spacing_m  # with region_layout "lattice"
    labeled_frames: int = 1304  # verified masks for stage 1, as many as the paper's
    train: TrainConfig = field(default_factory=lambda: TrainConfig(recordings=Path()))
    grid: GridSpec = field(default_factory=GridSpec)
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    workers: int = 2  # evaluation worker processes
    ray_address: str | None = None  # run the evaluation's trials on this Ray cluster
    seeds: tuple[int, ...] = (0,)  # one whole pipeline per seed, in OUTPUT/seed-N/
    recordings: Path | None = None  # train on these demos instead of making expert ones

    def __post_init__(self) -> None:
        if self.region is None and self.region_layout != DemosConfig.region_layout:
            raise ValueError(f"region layout {self.region_layout!r} needs a region (--region)")
        if self.recordings is not None and self.region is not None:
            raise ValueError("--region places expert demos; with --recordings there are none")
        if self.recordings is not None and not any(_demo_paths(self.recordings)):
            raise ValueError(f"{self.recordings}: no recordings to train on")
        if not self.seeds:
            raise ValueError("no seed to run; give at least one with --seeds")
        repeated = [seed for seed in dict.fromkeys(self.seeds) if self.seeds.count(seed) > 1]
        if repeated:
            raise ValueError(f"seed {repeated[0]} given twice; each seed is one training")

    def seed_folder(self, seed: int) -> Path:
        """Where one seed's demos, training, evaluation and pipeline.md go."""
        return self.output / f"seed-{seed}"

    def recordings_folder(self, seed: int) -> Path:
        """The demos one seed trains on."""
        return self.recordings or self.seed_folder(seed) / "recordings"


def _demo_paths(recordings: Path) -> list[Path]:
    """The folder's finished recordings (partial files left by a crash are not demos)."""
    paths = sorted(recordings.glob(f"*{contract.RECORDING_SUFFIX}"))
    return [path for path in paths if not contract.is_partial(path)]


def _timed(timings: dict[str, float], step: str, run: Callable[[], _Result]) -> _Result:
    start_s = time.perf_counter()
    result = run()
    timings[step] = time.perf_counter() - start_s
    return result


def _make_demos(config: PipelineConfig, recordings: Path, seed: int) -> None:
    if config.recordings is not None or (recordings / SUMMARY_FILE).exists():
        return
    make_demos(
        DemosConfig(
            folder=recordings,
            episodes=config.episodes,
            seed=seed,
            region=config.region,
            region_layout=config.region_layout,
            lattice_spacing_m=config.lattice_spacing_m,
        )
    )


def _label(config: PipelineConfig, recordings: Path) -> int:
    """Pre-annotate every frame; verify evenly spaced frames up to `labeled_frames`."""
    lengths = {}
    for path in _demo_paths(recordings):
        preannotate_from_ground_truth(recordings, path)
        with open_recording(path) as recording:
            lengths[path] = len(recording)
    total = sum(lengths.values())
    stride = max(1, -(-total // config.labeled_frames))
    verified = 0
    for path, length in lengths.items():
        indices = range(0, length, stride)
        verify_frames(recordings, path, indices)
        verified += len(indices)
    return verified


def run_seed(config: PipelineConfig, seed: int) -> dict[str, Any]:
    """Run (or resume) every step for one seed in its folder; write its pipeline.json and
    pipeline.md; return its record."""
    folder = config.seed_folder(seed)
    recordings = config.recordings_folder(seed)
    folder.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    _timed(timings, "demos", lambda: _make_demos(config, recordings, seed))
    verified = _timed(timings, "labels (pre-annotate + verify)", lambda: _label(config, recordings))
    train_config = replace(
        config.train,
        recordings=recordings,
        output=folder / "run",
        conditions=ConditionFilter(bowls=("TG",), foods=("granular",)),
        verified_only=True,
        resume=True,
        seed=seed,
    )
    result = _timed(timings, "training (both stages)", lambda: train(train_config))
    evaluation = EvaluationConfig(
        output=folder / "eval",
        checkpoint=result.checkpoint,
        grid=replace(config.grid, base_seed=seed),
        rollout=config.rollout,
        workers=config.workers,
        ray_address=config.ray_address,
    )
    summary = _timed(timings, "evaluation grid", lambda: evaluate(evaluation, folder.name))
    record = {
        "seed": seed,
        "episodes": len(_demo_paths(recordings)),
        "verified_frames": verified,
        "attention_quality": asdict(result.quality),
        "timings_s": timings,
        "mean_score": summary["overall"]["means"],
    }
    (folder / RECORD_FILE).write_text(json.dumps(record, indent=2))
    _write_markdown(folder, [record], evaluation.output / "report.md")
    return record


def run_pipeline(config: PipelineConfig) -> dict[str, Any]:
    """Every seed's pipeline, then the report over the seeds in the output folder; write
    pipeline.json and pipeline.md there; return the record."""
    records = [run_seed(config, seed) for seed in config.seeds]
    runs = {
        config.seed_folder(seed).name: config.seed_folder(seed) / "eval" for seed in config.seeds
    }
    summary = combine(runs, config.output)
    record = {"seeds": records, "mean_score": summary["overall"]["means"]}
    (config.output / RECORD_FILE).write_text(json.dumps(record, indent=2))
    _write_markdown(config.output, records, config.output / "report.md")
    return record


def _write_markdown(folder: Path, records: list[dict[str, Any]], report: Path) -> None:
    """Each seed's step timings and sizes side by side, then the evaluation report."""
    header = ["", *(f"seed {record['seed']}" for record in records)]
    lines = ["# avil pipeline", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for step in records[0]["timings_s"]:
        cells = [f"{record['timings_s'][step] / 60:.1f} min" for record in records]
        lines.append(f"| {step} | " + " | ".join(cells) + " |")
    for name, key in (("demo episodes", "episodes"), ("verified masks", "verified_frames")):
        lines.append(f"| {name} | " + " | ".join(str(record[key]) for record in records) + " |")
    lines += ["", report.read_text()]
    (folder / MARKDOWN_FILE).write_text("\n".join(lines))
