"""Make N scripted-expert demonstrations over a grid of named conditions, and summarise them.

Episode i goes to condition i modulo the grid size (bowls x foods x positions x distractor
settings, in that nesting order) with scene seed `seed + i`, so N episodes spread evenly
and the same config makes the same episodes. Each episode is one recording named
`expert_<bowl>_<food>_<position>[_distractors]_seed<seed>.mcap` in the folder; partial
files a crash left there are recovered first. The score distribution per condition is
written beside the recordings as `SUMMARY_FILE` (JSON).

Episodes run on a `collector.executor` backend: in this process (the default), in local
worker processes, or as tasks on a Ray cluster. Wherever it runs, a worker records its
episode in a scratch folder of its own machine and returns the finished file's bytes; this
process writes them into the folder atomically, so the folder needs no shared storage and
holds only finished recordings (an episode cut off by a stop is not kept).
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

from tqdm import tqdm

from collector.executor import ExecutorConfig, WorkerSetup, start_executor, write_returned_file
from collector.expert.scripted_expert import ExpertConfig, ExpertEpisode, record_expert_episode
from collector.recording import contract
from collector.recording.recovery import RecoveryResult, recover_folder
from collector.sim.conditions import BOWLS, FOODS, POSITIONS_M, lookup
from collector.sim.ik import SpoonIK
from collector.sim.scene_config import SceneConfig

SUMMARY_FILE = "demos_summary.json"
DISTRACTOR_SETTINGS: dict[str, tuple[bool, ...]] = {
    "off": (False,),
    "on": (True,),
    "both": (False, True),
}
SCORES: tuple[float, ...] = (1.0, 0.7, 0.0)  # the paper's success scores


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
    bowls: tuple[str, ...] = ("TG",)  # names in conditions.BOWLS
    foods: tuple[str, ...] = ("granular",)  # names in conditions.FOODS
    positions: tuple[str, ...] = ("P1", "P2", "P3")  # names in conditions.POSITIONS_M
    distractors: str = "off"  # a key of DISTRACTOR_SETTINGS
    seed: int = 0  # episode i has scene seed `seed + i`
    jitter_m: float = 0.02  # bowl placement jitter, ± metres in x and y
    expert: ExpertConfig = dataclasses.field(default_factory=ExpertConfig)

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes}")
        for kind, names, table in (
            ("bowl", self.bowls, BOWLS),
            ("food", self.foods, FOODS),
            ("position", self.positions, POSITIONS_M),
        ):
            if not names:
                raise ValueError(f"name at least one {kind}")
            for name in names:
                lookup(kind, name, table)
        lookup("distractors setting", self.distractors, DISTRACTOR_SETTINGS)
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")

    def grid(self) -> list[Condition]:
        return [
            Condition(*cell)
            for cell in itertools.product(
                self.bowls, self.foods, self.positions, DISTRACTOR_SETTINGS[self.distractors]
            )
        ]

    def planned_episodes(self) -> list[tuple[Condition, SceneConfig, str]]:
        """(condition, scene config, recording name) of every episode, in order."""
        grid = self.grid()
        planned = []
        for index in range(self.episodes):
            condition = grid[index % len(grid)]
            seed = self.seed + index
            scene_config = SceneConfig(
                bowl=condition.bowl,
                food=condition.food,
                position=condition.position,
                distractors=condition.distractors,
                jitter_m=self.jitter_m,
                seed=seed,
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


@dataclass(frozen=True)
class ReturnedEpisode:
    """A worker's finished episode: how it went, and its recording's bytes."""

    index: int
    episode: ExpertEpisode  # its path is in the worker's scratch folder
    recording: bytes


_worker_ik: SpoonIK | None = None


def _init_worker() -> None:
    """One IK solver per worker process, reused by its episodes (same robot MJCF)."""
    global _worker_ik
    _worker_ik = SpoonIK()


def record_returned_episode(job: EpisodeJob) -> ReturnedEpisode:
    """Record one episode in a scratch folder of this machine and return it as bytes."""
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
    jobs = [
        EpisodeJob(index, scene_config, name, config.expert)
        for index, (_, scene_config, name) in enumerate(planned)
    ]
    done: dict[int, tuple[Condition, ExpertEpisode]] = {}
    try:
        with (
            start_executor(executor, WorkerSetup(_init_worker)) as workers,
            tqdm(total=len(jobs), desc="expert demos", unit="episode", disable=not progress) as bar,
        ):
            for returned in workers.map_unordered(record_returned_episode, jobs):
                condition, _, name = planned[returned.index]
                path = contract.recording_path(folder, name)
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
