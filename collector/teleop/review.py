"""`EpisodeReview`: a stopped episode on a timeline, trimmed before it is saved.

Stopping closes the episode's file with its automatic score; the review reads its frames
back with the recording reader (a frame per slider position) and holds the frames to keep.
The default keeps the whole episode up to its idle tail (`default_frames_kept`); saving
writes only the frames kept (`collector.recording.trim`), and the warnings of the episode
are shown by the frames they are about.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from collector.recording import contract
from collector.recording.arm_motion import first_motion_frame, idle_tail_start
from collector.recording.reader import Recording, open_recording
from collector.recording.trim import check_frames_kept
from collector.teleop.data_warnings import DataWarning


@dataclass(frozen=True)
class FramesKept:
    """Frames `first` to `last` of a recording, both included."""

    first: int
    last: int

    @property
    def count(self) -> int:
        return self.last - self.first + 1


@dataclass(frozen=True)
class FrameWarning:
    """A warning of the episode and the frames of the file it is about."""

    warning: DataWarning
    first_frame: int
    last_frame: int

    def describe(self) -> str:
        return (
            f"{self.warning.kind.value}, frames {self.first_frame}-{self.last_frame} "
            f"({self.warning.detail})"
        )


def default_frames_kept(
    joints_rad: np.ndarray, camera_hz: float, still_kept_s: float
) -> FramesKept:
    """The frames a trim keeps by default: from `still_kept_s` before the arm first moves to
    `still_kept_s` into its idle tail (`collector.recording.arm_motion`); everything when the
    arm never moves or when fewer than `contract.MIN_EPISODE_FRAMES` would be kept."""
    count = len(joints_rad)
    everything = FramesKept(0, max(count - 1, 0))
    moving_from = first_motion_frame(joints_rad)
    if moving_from is None:
        return everything
    still_frames = round(still_kept_s * camera_hz)
    kept = FramesKept(
        max(0, moving_from - still_frames),
        min(count - 1, idle_tail_start(joints_rad) + still_frames),
    )
    return kept if kept.count >= contract.MIN_EPISODE_FRAMES else everything


class EpisodeReview:
    """The stopped episode's file, open for its frames, and the frames to keep; `close()`."""

    def __init__(
        self,
        path: Path,
        auto_score: float,
        default: FramesKept,
        warnings: list[FrameWarning],
    ) -> None:
        self.path = path
        self.auto_score = auto_score
        self.default = default
        self.warnings = warnings
        self._recording: Recording = open_recording(path)
        self.frame_count = len(self._recording)
        self.camera_hz = self._recording.camera_hz
        self.kept = default

    def frame_rgb(self, index: int) -> np.ndarray:
        """Frame `index` of the episode (clipped to its frames), HxWx3 uint8."""
        return self._recording.frame_rgb(int(np.clip(index, 0, self.frame_count - 1)))

    def keep(self, first: int, last: int) -> FramesKept:
        """Keep frames `first` to `last`; out of range or too few is refused (ValueError)."""
        check_frames_kept(Path(self.path.name), self.frame_count, first, last)
        self.kept = FramesKept(first, last)
        return self.kept

    def duration_s(self, frames: int) -> float:
        return frames / self.camera_hz

    def close(self) -> None:
        self._recording.close()


def frame_warnings(
    warnings: list[DataWarning], first_frame_index: int, frame_count: int, camera_hz: float
) -> list[FrameWarning]:
    """`warnings` (simulated seconds since the recording started) as frames of the file,
    whose frame 0 is the station's frame `first_frame_index`; warnings wholly before the
    first frame written are left out."""
    placed = []
    for warning in warnings:
        first = max(0, round(warning.start_s * camera_hz) - first_frame_index)
        last = min(frame_count - 1, round(warning.end_s * camera_hz) - first_frame_index)
        if last >= 0 and first <= last:
            placed.append(FrameWarning(warning, first, last))
    return placed
