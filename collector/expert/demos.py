"""Make N scripted-expert demonstrations over a grid of named conditions, and summarise them.

Episode i goes to condition i modulo the grid size (bowls x foods x positions x distractor
settings, in that nesting order) with scene seed `seed + i`, so N episodes spread evenly
and the same config makes the same episodes. With a table region instead of named positions,
episode i's bowl stands at its own point of the region (position name `region` in its
metadata, the point itself in the metadata's condition set): uniform over the region's area,
or the points of a lattice over it taken in a seeded order, each jittered by `jitter_m`.
Each episode is one recording named
`expert_<bowl>_<food>_<position>[_distractors]_seed<seed>.mcap` in the folder; partial files
a crash left there are recovered first. The score distribution per condition is written
beside the recordings as `SUMMARY_FILE` (JSON).

Episodes run on a `collector.executor` backend: in this process (the default), in local
worker processes, or as tasks on a Ray cluster. On this machine a worker records straight
into the folder, so a crash leaves a partial file there that the next start recovers. On
Ray a worker records in a scratch folder of its own machine and returns the finished file's
bytes, which this process writes into the folder atomically: the folder needs no shared
storage, and an episode cut off on a remote node is not kept.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from collector.executor import ExecutorConfig, WorkerSetup, start_executor, write_returned_file
from collector.expert.scripted_expert import ExpertConfig, ExpertEpisode, record_expert_episode
from collector.recording import contract
from collector.recording.recovery import RecoveryResult, recover_folder
from collector.sim.conditions import PAPER_CONDITIONS, ConditionSet, lookup
from collector.sim.ik import SpoonIK
from collector.sim.scene_config import SceneConfig
from collector.sim.table_region import TableRegion

SUMMARY_FILE = "demos_summary.json"
DISTRACTOR_SETTINGS: dict[str, tuple[bool, ...]] = {
    "off": (False,),
    "on": (True,),
    "both": (False, True),
}
SCORES: tuple[float, ...] = (1.0, 0.7, 0.0)  # the paper's success scores
REGION_POSITION = "region"  # the position name of an episode placed in a table region
REGION_LAYOUTS: tuple[str, ...] = ("uniform", "lattice")


@dataclass(frozen=True)
class Condition:
    """One cell of the condition grid."""

    bowl: str
    food: str
    position: str
    distractors: bool

    @property
    def label(self) -> str:
        """`TG/granular/P1`, with `/distractors` when they are on."""
        parts = (self.bowl, self.food, self.position, *(("distractors",) * self.distractors))
        return "/".join(parts)


@dataclass(frozen=True)
class DemosConfig:
    """What to make: how many episodes, over which conditions, from which seed. The
    defaults are the paper's training set: the TG bowl with granular food at P1-P3."""

    folder: Path  # the recordings folder; created if missing
    episodes: int = 15
    bowls: tuple[str, ...] = ("TG",)  # bowl names of `conditions`
    foods: tuple[str, ...] = ("granular",)  # food names of `conditions`
    positions: tuple[str, ...] = ("P1", "P2", "P3")  # position names; unused with `region`
    distractors: str = "off"  # a key of DISTRACTOR_SETTINGS
    seed: int = 0  # episode i has scene seed `seed + i`
    jitter_m: float = 0.02  # bowl placement jitter, ± metres in x and y
    expert: ExpertConfig = dataclasses.field(default_factory=ExpertConfig)
    region: TableRegion | None = None  # bowls over this region instead of at `positions`
    region_layout: str = "uniform"  # one of REGION_LAYOUTS
    lattice_spacing_m: float = 0.08  # distance between lattice points (region_layout lattice)
    distractor_set: str = "paper"  # the props placed when distractors are on
    conditions: ConditionSet = dataclasses.field(default_factory=lambda: PAPER_CONDITIONS)

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes}")
        for kind, names, table in (
            ("bowl", self.bowls, self.conditions.bowls),
            ("food", self.foods, self.conditions.foods),
            ("position", self.positions, self.conditions.positions_m),
        ):
            if kind == "position" and self.region is not None:
                continue
            if not names:
                raise ValueError(f"name at least one {kind}")
            for name in names:
                lookup(kind, name, table)
        lookup("distractors setting", self.distractors, DISTRACTOR_SETTINGS)
        self.conditions.distractor_set(self.distractor_set)
        lookup("region layout", self.region_layout, dict.fromkeys(REGION_LAYOUTS))
        if self.lattice_spacing_m <= 0:
            raise ValueError(f"lattice spacing must be > 0 m, got {self.lattice_spacing_m:g}")
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")

    def grid(self) -> list[Condition]:
        positions = self.positions if self.region is None else (REGION_POSITION,)
        return [
            Condition(*cell)
            for cell in itertools.product(
                self.bowls, self.foods, positions, DISTRACTOR_SETTINGS[self.distractors]
            )
        ]

    def region_points_m(self) -> np.ndarray:
        """(episodes, 2) nominal bowl centre of each episode in the region (seeded)."""
        if self.region is None:
            raise ValueError("no table region to place bowls in")
        rng = np.random.default_rng(self.seed)
        if self.region_layout == "uniform":
            return self.region.uniform_points(self.episodes, rng)
        lattice = self.region.lattice_points(self.lattice_spacing_m)
        order = rng.permutation(len(lattice))
        return lattice[order[np.arange(self.episodes) % len(lattice)]]

    def planned_episodes(self) -> list[tuple[Condition, SceneConfig, str]]:
        """(condition, scene config, recording name) of every episode, in order."""
        grid = self.grid()
        points = None if self.region is None else self.region_points_m()
        planned = []
        for index in range(self.episodes):
            condition = grid[index % len(grid)]
            seed = self.seed + index
            conditions = self.conditions
            if points is not None:
                xy = (float(points[index, 0]), float(points[index, 1]))
                conditions = conditions.with_positions({REGION_POSITION: xy})
            scene_config = SceneConfig(
                bowl=condition.bowl,
                food=condition.food,
                position=condition.position,
                distractors=condition.distractors,
                distractor_set=self.distractor_set,
                jitter_m=self.jitter_m,
                seed=seed,
                conditions=conditions,
            )
            name = f"expert_{condition.label.replace('/', '_')}_seed{seed:04d}"
            planned.append((condition, scene_config, name))
        return planned


@dataclass(frozen=True)
class ScoreDistribution:
    """How the episodes of one condition (or of all) scored."""

    episodes: int
    score_counts: dict[str, int]  # "1" / "0.7" / "0" -> episodes with that score
    mean_score: float
    mean_in_spoon: float  # food pieces in the spoon after the hold
    mean_spilled: float  # food pieces spilled

    @classmethod
    def of(cls, episodes: list[ExpertEpisode]) -> ScoreDistribution:
        counts = {f"{score:g}": 0 for score in SCORES}
        for episode in episodes:
            counts[f"{episode.outcome.score:g}"] += 1
        count = max(len(episodes), 1)
        return cls(
            episodes=len(episodes),
            score_counts=counts,
            mean_score=sum(episode.outcome.score for episode in episodes) / count,
            mean_in_spoon=sum(episode.food_state.in_spoon for episode in episodes) / count,
            mean_spilled=sum(episode.food_state.spilled for episode in episodes) / count,
        )


@dataclass(frozen=True)
class DemosSummary:
    """What `make_demos` made: every episode, and the scores per condition and overall."""

    folder: Path
    episodes_requested: int
    recovered: list[RecoveryResult]  # partial files found in the folder at the start
    episodes: list[tuple[Condition, ExpertEpisode]]
    by_condition: dict[str, ScoreDistribution]  # condition label -> distribution
    overall: ScoreDistribution

    @classmethod
    def of(
        cls,
        config: DemosConfig,
        recovered: list[RecoveryResult],
        episodes: list[tuple[Condition, ExpertEpisode]],
    ) -> DemosSummary:
        by_condition = {
            condition.label: ScoreDistribution.of(
                [episode for done, episode in episodes if done == condition]
            )
            for condition in config.grid()
        }
        return cls(
            folder=config.folder,
            episodes_requested=config.episodes,
            recovered=recovered,
            episodes=episodes,
            by_condition=by_condition,
            overall=ScoreDistribution.of([episode for _, episode in episodes]),
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "episodes_requested": self.episodes_requested,
            "episodes_made": len(self.episodes),
            "recovered_partial_files": [
                result.partial_path.name for result in self.recovered if result.problem is None
            ],
            "partial_files_left": [
                result.problem for result in self.recovered if result.problem is not None
            ],
            "by_condition": {
                label: dataclasses.asdict(distribution)
                for label, distribution in self.by_condition.items()
            },
            "overall": dataclasses.asdict(self.overall),
            "episodes": [
                {
                    "file": episode.path.name,
                    "condition": condition.label,
                    "seed": episode.scene_config.seed,
                    "score": episode.outcome.score,
                    "food_state": episode.food_state.to_dict(),
                    "frames": episode.frame_count,
                }
                for condition, episode in self.episodes
            ],
        }


@dataclass(frozen=True)
class EpisodeJob:
    """One planned episode, as a worker gets it."""

    index: int  # its place in `DemosConfig.planned_episodes`
    scene_config: SceneConfig
    name: str
    expert: ExpertConfig
    folder: Path | None  # record into this folder (same machine); None: return the bytes


@dataclass(frozen=True)
class ReturnedEpisode:
    """A worker's finished episode: how it went, and its recording's bytes when it was
    recorded in a scratch folder of another machine."""

    index: int
    episode: ExpertEpisode
    recording: bytes | None


_worker_ik: SpoonIK | None = None


def _init_worker() -> None:
    """One IK solver per worker process, reused by its episodes (same robot MJCF)."""
    global _worker_ik
    _worker_ik = SpoonIK()


def record_episode_job(job: EpisodeJob) -> ReturnedEpisode:
    """Record one episode into the job's folder, or in a scratch folder of this machine
    and return it as bytes."""
    if job.folder is not None:
        episode = record_expert_episode(
            job.scene_config, job.folder, job.name, job.expert, _worker_ik
        )
        return ReturnedEpisode(job.index, episode, None)
    with tempfile.TemporaryDirectory(prefix="avil-demo-") as scratch:
        episode = record_expert_episode(
            job.scene_config, Path(scratch), job.name, job.expert, _worker_ik
        )
        return ReturnedEpisode(job.index, episode, episode.path.read_bytes())


def make_demos(
    config: DemosConfig, progress: bool = True, executor: ExecutorConfig | None = None
) -> DemosSummary:
    """Recover the folder's partial files, record every planned episode on `executor` (this
    process by default), and write the summary to `folder/SUMMARY_FILE`, also when stopped
    part-way (then it holds the episodes finished). A name that exists already is refused
    before anything is made."""
    executor = executor or ExecutorConfig(workers=1)
    folder = config.folder
    folder.mkdir(parents=True, exist_ok=True)
    recovered = recover_folder(folder)
    planned = config.planned_episodes()
    for _, _, name in planned:
        existing = contract.recording_path(folder, name)
        if existing.exists():
            raise FileExistsError(f"{existing}: exists already; choose another seed")
    job_folder = folder if executor.ray_address is None else None
    jobs = [
        EpisodeJob(index, scene_config, name, config.expert, job_folder)
        for index, (_, scene_config, name) in enumerate(planned)
    ]
    done: dict[int, tuple[Condition, ExpertEpisode]] = {}
    try:
        with (
            start_executor(executor, WorkerSetup(_init_worker)) as workers,
            tqdm(total=len(jobs), desc="expert demos", unit="episode", disable=not progress) as bar,
        ):
            for returned in workers.map_unordered(record_episode_job, jobs):
                condition, _, name = planned[returned.index]
                path = contract.recording_path(folder, name)
                if returned.recording is not None:
                    write_returned_file(path, returned.recording)
                done[returned.index] = (condition, dataclasses.replace(returned.episode, path=path))
                bar.set_postfix_str(
                    f"last {condition.label}: score {returned.episode.outcome.score:g}"
                )
                bar.update()
    finally:
        summary = DemosSummary.of(config, recovered, [done[index] for index in sorted(done)])
        write_summary(summary, folder / SUMMARY_FILE)
    return summary


def write_summary(summary: DemosSummary, path: Path) -> None:
    """Write the summary as JSON, atomically (temp file, then rename)."""
    temp = path.with_name(path.name + ".tmp")
    temp.write_text(json.dumps(summary.to_dict(), indent=2) + "\n")
    os.replace(temp, path)
