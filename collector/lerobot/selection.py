"""Which recordings of a folder an export takes: the filters, and the checks each one passes.

Every `*.mcap` entry of the folder is listed (`collector.recording.catalog`); one that cannot
be read, a partial or a damaged file stops the export with its problem, since leaving it out
silently would lose an episode. The filters keep the episodes of the given bowls, foods and
positions, those with at least one frame whose labels a person verified in the labeler's store
beside the recordings (`labeler.sqlite_store.default_db_path`), and those scored at least a
minimum (the operator's override where there is one). Each kept recording must then pass
`verify_recording`, have every frame (no frames lost to a recovery: a LeRobot episode is one
frame every 1/fps) and share the camera size and rate of the first.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from collector.lerobot.errors import ExportError
from collector.recording import contract
from collector.recording.catalog import RecordingListing, list_recordings
from collector.recording.reader import open_recording
from collector.recording.types import CameraIntrinsics
from collector.recording.verify import verify_recording
from labeler.recording_paths import recording_id
from labeler.sqlite_store import SqliteLabelStore, default_db_path


@dataclass(frozen=True)
class EpisodeFilter:
    """What an export keeps; the defaults keep every recording."""

    bowls: tuple[str, ...] = ()  # empty: any bowl
    foods: tuple[str, ...] = ()
    positions: tuple[str, ...] = ()
    verified_labels: bool = False  # only episodes with at least one verified labeled frame
    min_score: float | None = None  # only episodes scored at least this (unscored ones not)

    def describe(self) -> str:
        """The filter as the command line spells it, or `no filter`."""
        parts = [
            *(f"--bowl {bowl}" for bowl in self.bowls),
            *(f"--food {food}" for food in self.foods),
            *(f"--position {position}" for position in self.positions),
            *(["--verified-labels"] if self.verified_labels else []),
            *([] if self.min_score is None else [f"--min-score {self.min_score:g}"]),
        ]
        return " ".join(parts) or "no filter"


@dataclass(frozen=True)
class SourceEpisode:
    """A recording an export takes, with what the dataset keeps of it."""

    path: Path
    frame_count: int
    bowl: str
    food: str
    position: str
    distractors: bool
    score: float | None  # the effective score; None when the episode was not scored
    scene_config: dict[str, Any]
    camera: CameraIntrinsics
    camera_hz: float

    @property
    def task(self) -> str:
        """The episode's task: one string per condition (bowl, food, position)."""
        return f"scoop {self.food} food from bowl {self.bowl} at position {self.position}"


def select_episodes(
    folder: Path, episode_filter: EpisodeFilter, progress: bool = True
) -> list[SourceEpisode]:
    """The recordings of `folder` that `episode_filter` keeps, by file name, each checked;
    ExportError naming the file or the filter when there is none or one fails."""
    if not folder.is_dir():
        raise ExportError(f"{folder}: not a folder")
    listings = list_recordings(folder)
    if not listings:
        raise ExportError(f"{folder}: no recordings (*{contract.RECORDING_SUFFIX})")
    for listing in listings:
        if listing.problem is not None:
            raise ExportError(f"{listing.path}: {listing.problem}")
    kept = [listing for listing in listings if _conditions_kept(listing, episode_filter)]
    if episode_filter.verified_labels:
        verified = _verified_frame_counts(folder, [listing.path for listing in kept])
        kept = [listing for listing in kept if verified[listing.path] > 0]
    if not kept:
        raise ExportError(
            f"{episode_filter.describe()} selects none of the {len(listings)} recording(s) "
            f"in {folder}"
        )
    for listing in tqdm(kept, desc="verify", unit="recording", disable=not progress):
        report = verify_recording(listing.path)
        if not report.ok:
            more = f" (and {len(report.problems) - 1} more)" if len(report.problems) > 1 else ""
            raise ExportError(f"{listing.path}: fails verify: {report.problems[0]}{more}")
    episodes = [_source_episode(listing) for listing in kept]
    _check_consistent(episodes)
    return episodes


def _conditions_kept(listing: RecordingListing, episode_filter: EpisodeFilter) -> bool:
    score = None if listing.outcome is None else listing.outcome.effective_score
    return (
        (not episode_filter.bowls or listing.bowl in episode_filter.bowls)
        and (not episode_filter.foods or listing.food in episode_filter.foods)
        and (not episode_filter.positions or listing.position in episode_filter.positions)
        and (
            episode_filter.min_score is None
            or (score is not None and score >= episode_filter.min_score)
        )
    )


def _verified_frame_counts(folder: Path, paths: Iterable[Path]) -> dict[Path, int]:
    """Frames with verified labels per recording, from the labeler's store in `folder`."""
    db_path = default_db_path(folder)
    if not db_path.is_file():
        raise ExportError(f"{db_path}: no label store (--verified-labels reads the labeler's)")
    with SqliteLabelStore(db_path) as store:
        return {path: store.progress(recording_id(folder, path)).verified for path in paths}


def _source_episode(listing: RecordingListing) -> SourceEpisode:
    with open_recording(listing.path) as recording:
        scene = recording.scene_config
        conditions = {key: scene.get(key) for key in contract.CONDITION_KEYS}
        missing = [key for key, value in conditions.items() if not isinstance(value, str)]
        if missing:
            raise ExportError(f"{listing.path}: its scene config names no {', '.join(missing)}")
        first, last = recording.frame_number(0), recording.frame_number(len(recording) - 1)
        if last - first + 1 != len(recording):
            lost = recording.metadata.recovery
            raise ExportError(
                f"{listing.path}: {lost.describe() if lost else 'frames are missing'}; a LeRobot "
                "episode holds every frame"
            )
        outcome = recording.metadata.outcome
        return SourceEpisode(
            path=listing.path,
            frame_count=len(recording),
            bowl=conditions[contract.SCENE_KEY_BOWL],
            food=conditions[contract.SCENE_KEY_FOOD],
            position=conditions[contract.SCENE_KEY_POSITION],
            distractors=bool(scene.get(contract.SCENE_KEY_DISTRACTORS, False)),
            score=None if outcome is None else outcome.effective_score,
            scene_config=scene,
            camera=recording.camera,
            camera_hz=recording.camera_hz,
        )


def _check_consistent(episodes: list[SourceEpisode]) -> None:
    """One dataset has one fps and one image size: every episode the first one's."""
    first = episodes[0]
    fps = round(first.camera_hz)
    if fps != first.camera_hz:
        raise ExportError(
            f"{first.path}: camera_hz {first.camera_hz:g} is not a whole number of frames per "
            "second (a LeRobot dataset's fps is an integer)"
        )
    size = (first.camera.width_px, first.camera.height_px)
    for episode in episodes[1:]:
        if episode.camera_hz != first.camera_hz:
            raise ExportError(
                f"{episode.path}: camera_hz {episode.camera_hz:g} differs from "
                f"{first.path.name}'s {first.camera_hz:g} (one dataset has one fps)"
            )
        if (episode.camera.width_px, episode.camera.height_px) != size:
            raise ExportError(
                f"{episode.path}: the camera is {episode.camera.width_px}x"
                f"{episode.camera.height_px} px, {first.path.name}'s {size[0]}x{size[1]} px "
                "(one dataset has one image size)"
            )
