"""`EpisodeRecorder`: record a running `Station` into one episode file.

Whoever drives the arm (the scripted expert, the browser teleop) calls `after_tick()` once
the episode starts and after every `station.step`. On every `ticks_per_frame`-th tick of the
station's clock the recorder requests a camera frame of that instant; frames are written in
order as the station hands them over, with the joints of that same instant and, where the
station has ground truth, the spoon tip, food state and bowl box of it too. Frame k is
therefore at exactly k / camera_hz seconds of the station's clock, whatever the wall clock
does.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from collector.recording.codecs import GROUND_TRUTH_TOPICS
from collector.recording.types import Outcome
from collector.recording.writer import EpisodeWriter, EpisodeWriterConfig
from collector.station import CameraFrame, Station, StationDescription


@dataclass(frozen=True)
class RecorderConfig:
    """Where the episode goes and how it is encoded; the rates are the station's."""

    folder: Path  # the recordings folder
    name: str  # file name without suffix
    operator: str  # a person's name, or "expert:<name>"
    jpeg_quality: int = 90  # 0-100


class EpisodeRecorder:
    """Camera frames and joint states of one episode, written as the station runs."""

    def __init__(self, station: Station, config: RecorderConfig) -> None:
        self.station = station
        self.ticks_per_frame = StationDescription.of(station).ticks_per_frame
        self._start_s = station.time_s
        self._writer = EpisodeWriter(
            EpisodeWriterConfig(
                folder=config.folder,
                name=config.name,
                operator=config.operator,
                scene_config=station.conditions,
                camera=station.camera,
                camera_hz=station.camera_hz,
                control_hz=station.control_hz,
                jpeg_quality=config.jpeg_quality,
                ground_truth_topics=GROUND_TRUTH_TOPICS if station.ground_truth() else (),
            )
        )
        self._frames_requested = 0
        self.last_frame_rgb: np.ndarray | None = None  # the newest frame written, for display

    @property
    def frames_written(self) -> int:
        return self._writer.frame_count

    @property
    def frames_requested(self) -> int:
        return self._frames_requested

    @property
    def path(self) -> Path:
        """The file being written (the partial file until `finish`)."""
        return self._writer.partial_path

    def after_tick(self) -> None:
        """Request a frame if this tick falls on the camera's grid; write finished frames."""
        station = self.station
        elapsed_ticks = round((station.time_s - self._start_s) * station.control_hz)
        if elapsed_ticks % self.ticks_per_frame == 0:
            station.request_frame(elapsed_ticks // self.ticks_per_frame)
            self._frames_requested += 1
        self._write(station.ready_frames())

    def finish(self, outcome: Outcome | None = None) -> Path:
        """Write every pending frame and close the file; `outcome` defaults to the success
        score of the station's ground truth now (unscored where it has none)."""
        self._write(self.station.wait_for_frames())
        if outcome is None:
            truth = self.station.ground_truth()
            outcome = None if truth is None else Outcome(truth.success_score)
        return self._writer.close(outcome)

    def discard(self) -> None:
        """Stop recording and delete the episode's file (frames still pending are dropped)."""
        self.station.wait_for_frames()
        self._writer.close(None).unlink(missing_ok=True)

    def _write(self, frames: list[CameraFrame]) -> None:
        for frame in frames:
            truth = frame.ground_truth
            known = (
                {}
                if truth is None
                else {
                    "bowl_box": truth.bowl_box,
                    "spoon_tip": truth.spoon_tip,
                    "food_state": truth.food_state,
                }
            )
            self._writer.write_frame(
                frame.frame_index,
                rgb=frame.rgb,
                joint_positions_rad=frame.joint_positions_rad,
                **known,
            )
            self.last_frame_rgb = frame.rgb
