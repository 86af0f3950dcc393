"""`EpisodeRecorder`: record a running `Station` into one episode file.

Whoever drives the arm (the scripted expert, the browser teleop) calls `after_tick()` once
the episode starts and after every `station.step`. On every `ticks_per_frame`-th tick of the
station's clock the recorder requests a camera frame of that instant; frames are written in
order as the station hands them over, with the joints of that same instant and, where the
station has ground truth, the spoon tip, food state and bowl box of it too. Frame k is
therefore at exactly k / camera_hz seconds of the station's clock, whatever the wall clock
does.

With a lead-in (`RecorderConfig.lead_in_s`) the episode starts when the arm first moves
(`collector.recording.arm_motion`): frames are held back until then, and only the last
`lead_in_s` of the wait before it is written. Frame k is then at k / camera_hz seconds after
the first frame kept. The file exists from the start either way.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from collector.recording.arm_motion import moved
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
    # None: every frame from the start is written. Seconds: frames wait until the arm first
    # moves, and this much of the still arm before it is kept.
    lead_in_s: float | None = None

    def __post_init__(self) -> None:
        if self.lead_in_s is not None and not self.lead_in_s >= 0:  # NaN too
            raise ValueError(f"lead_in_s {self.lead_in_s:g}: must be a number of seconds >= 0")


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
        self.joints_written_rad: list[np.ndarray] = []  # of every frame written, in order
        # Frames held back until the arm moves, and the station frame index of file frame 0.
        self._lead_in: deque[CameraFrame] | None = None
        self._first_frame_index: int | None = 0
        self._start_joints_rad: np.ndarray | None = None  # the arm as the episode started
        if config.lead_in_s is not None:
            self._lead_in = deque(maxlen=round(config.lead_in_s * station.camera_hz) + 1)
            self._first_frame_index = None

    @property
    def frames_written(self) -> int:
        return self._writer.frame_count

    @property
    def frames_requested(self) -> int:
        return self._frames_requested

    @property
    def waiting_for_motion(self) -> bool:
        """Whether frames are held back until the arm first moves (nothing written yet)."""
        return self._first_frame_index is None

    @property
    def first_frame_index(self) -> int | None:
        """The station's frame index (frames since the recording started) of file frame 0;
        None while waiting for the arm to move."""
        return self._first_frame_index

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
        self._write_lead_in()  # the arm never moved: the last of the wait is the episode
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
            if self._lead_in is not None and self._first_frame_index is None:
                if self._start_joints_rad is None:
                    self._start_joints_rad = np.asarray(frame.joint_positions_rad, dtype=float)
                self._lead_in.append(frame)
                if moved(frame.joint_positions_rad, self._start_joints_rad):
                    self._write_lead_in()
            else:
                self._write_frame(frame)

    def _write_lead_in(self) -> None:
        """Write the frames held back, the first of them as frame 0."""
        if self._lead_in is None or not self._lead_in:
            return
        self._first_frame_index = self._lead_in[0].frame_index
        frames = list(self._lead_in)
        self._lead_in.clear()
        for frame in frames:
            self._write_frame(frame)

    def _write_frame(self, frame: CameraFrame) -> None:
        assert self._first_frame_index is not None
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
            frame.frame_index - self._first_frame_index,
            rgb=frame.rgb,
            joint_positions_rad=frame.joint_positions_rad,
            **known,
        )
        self.last_frame_rgb = frame.rgb
        self.joints_written_rad.append(np.asarray(frame.joint_positions_rad, dtype=float))
