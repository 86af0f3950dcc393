"""The whole pipeline in one call: expert demos → verified masks → training → evaluation.

    pipeline/recordings/   the paper's training set: TG bowl, granular food, P1–P3
    pipeline/run/          the avil-train run folder (checkpoint, curves, attention maps)
    pipeline/eval/         the avil-eval results, report and charts
    pipeline/pipeline.md   the report with how long each step took

Labels come from the simulation's ground-truth boxes, pre-annotated and then verified on
evenly spaced frames up to `labeled_frames` (the paper labeled 1,304); stage 1 trains on
the verified frames only. Every step resumes: run it again after an interruption.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, TypeVar

from avil_model.config import ConditionFilter, TrainConfig
from avil_model.evaluation.cli import evaluate
from avil_model.evaluation.grid import GridSpec
from avil_model.evaluation.rollout import RolloutConfig
from avil_model.evaluation.runner import EvaluationConfig
from avil_model.training.train import train
from collector.expert.demos import SUMMARY_FILE, DemosConfig, make_demos
from collector.recording import contract
from collector.recording.reader import open_recording
from labeler.preannotate import preannotate_from_ground_truth, verify_frames

_Result = TypeVar("_Result")


@dataclass(frozen=True)
class PipelineConfig:
    """Sizes of each step; the defaults follow the paper where it says."""

    output: Path = Path("pipeline")
    episodes: int = 30  # expert demos over TG + granular at P1, P2, P3
    labeled_frames: int = 1304  # verified masks for stage 1, as many as the paper's
    train: TrainConfig = field(default_factory=lambda: TrainConfig(recordings=Path()))
    grid: GridSpec = field(default_factory=GridSpec)
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    workers: int = 2  # evaluation worker processes
    seed: int = 0

    @property
    def recordings(self) -> Path:
        return self.output / "recordings"


def _timed(timings: dict[str, float], step: str, run: Callable[[], _Result]) -> _Result:
    start_s = time.perf_counter()
    result = run()
    timings[step] = time.perf_counter() - start_s
    return result


def _make_demos(config: PipelineConfig) -> None:
    if (config.recordings / SUMMARY_FILE).exists():
        return
    make_demos(DemosConfig(folder=config.recordings, episodes=config.episodes, seed=config.seed))


def _label(config: PipelineConfig) -> int:
    """Pre-annotate every frame; verify evenly spaced frames up to `labeled_frames`."""
    paths = sorted(config.recordings.glob(f"*{contract.RECORDING_SUFFIX}"))
    paths = [path for path in paths if not contract.is_partial(path)]
    lengths = {}
    for path in paths:
        preannotate_from_ground_truth(config.recordings, path)
        with open_recording(path) as recording:
            lengths[path] = len(recording)
    total = sum(lengths.values())
    stride = max(1, -(-total // config.labeled_frames))
    verified = 0
    for path, length in lengths.items():
        indices = range(0, length, stride)
        verify_frames(config.recordings, path, indices)
        verified += len(indices)
    return verified


def run_pipeline(config: PipelineConfig) -> dict[str, Any]:
    """Run (or resume) every step; write pipeline.json and pipeline.md; return the record."""
    config.output.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    _timed(timings, "expert demos", lambda: _make_demos(config))
    verified = _timed(timings, "labels (pre-annotate + verify)", lambda: _label(config))
    train_config = replace(
        config.train,
        recordings=config.recordings,
        output=config.output / "run",
        conditions=ConditionFilter(bowls=("TG",), foods=("granular",)),
        verified_only=True,
        resume=True,
        seed=config.seed,
    )
    result = _timed(timings, "training (both stages)", lambda: train(train_config))
    evaluation = EvaluationConfig(
        output=config.output / "eval",
        checkpoint=result.checkpoint,
        grid=replace(config.grid, base_seed=config.seed),
        rollout=config.rollout,
        workers=config.workers,
    )
    summary = _timed(timings, "evaluation grid", lambda: evaluate(evaluation))
    record = {
        "episodes": config.episodes,
        "verified_frames": verified,
        "attention_quality": asdict(result.quality),
        "timings_s": timings,
        "mean_score": summary["mean_score"],
    }
    (config.output / "pipeline.json").write_text(json.dumps(record, indent=2))
    _write_markdown(config, record)
    return record


def _write_markdown(config: PipelineConfig, record: dict[str, Any]) -> None:
    lines = ["# avil pipeline", "", "| step | wall time |", "|---|---|"]
    lines += [
        f"| {step} | {seconds / 60:.1f} min |" for step, seconds in record["timings_s"].items()
    ]
    lines += [
        "",
        f"{record['episodes']} expert episodes, {record['verified_frames']} verified masks.",
        "",
    ]
    lines.append((config.output / "eval" / "report.md").read_text())
    (config.output / "pipeline.md").write_text("\n".join(lines))
