"""`TeleopSession`: the simulated station, the arm under teleop, and the episode recorded.

Everything the page controls happens here, with no browser involved, one call at a time
from the simulation loop's thread. An episode goes IDLE → RECORDING → REVIEW, then SAVED
(back to IDLE) or discarded. Starting always resets the scene first, so every demo begins
like the paper's: the arm at its start pose over a settled heap of food. The file holds the
demonstration only: its first frame is `lead_in_s` before the spoon first moves, and the
review trims the rest (`collector.teleop.review`).

While recording, the state is checked for what spoils the data (`data_warnings`). Stopping
freezes the automatic score of that instant and closes the file with it, to be reviewed:
saving rewrites it with the frames kept and the operator's override, if any (a crash in
review leaves the whole episode saved with its automatic score); discarding deletes it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from collector.capture.episode_recorder import EpisodeRecorder, RecorderConfig
from collector.recording import contract
from collector.recording.contract import DEFAULT_CAMERA_HZ
from collector.recording.trim import trim_recording
from collector.recording.types import Outcome
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from collector.teleop.controller import TeleopController
from collector.teleop.data_warnings import (
    DataWarning,
    DataWarningLog,
    StateChecker,
    WarningThresholds,
    long_episode,
)
from collector.teleop.limits import BowlKeepOut, WorkspaceLimits
from collector.teleop.review import EpisodeReview, default_frames_kept, frame_warnings


class EpisodeState(enum.Enum):
    IDLE = "idle"
    RECORDING = "recording"
    REVIEW = "review"  # stopped, score frozen, waiting for save or discard


@dataclass(frozen=True)
class SessionConfig:
    """Where episodes go, who records them, and what an episode keeps."""

    folder: Path = contract.DEFAULT_RECORDINGS_DIR
    operator: str = "operator"  # a person's name, written into every recording
    camera_hz: float = DEFAULT_CAMERA_HZ  # the simulated camera's rate, recorded
    # The still arm kept before the spoon first moves, as the scripted expert's demos start.
    lead_in_s: float = contract.STILL_START_S
    # The idle tail the default trim keeps after the arm's last motion.
    tail_kept_s: float = contract.STILL_START_S
    warnings: WarningThresholds = field(default_factory=WarningThresholds)

    def __post_init__(self) -> None:
        for name in ("lead_in_s", "tail_kept_s"):
            seconds = getattr(self, name)
            if not seconds >= 0:  # NaN too
                raise ValueError(f"{name} {seconds:g}: must be a number of seconds >= 0")


class TeleopSession:
    """One scene at a time as a `SimStation`, driven by a `TeleopController`, recorded on
    demand. Everything but building the station and checking its state goes through the
    station's protocol."""

    def __init__(
        self,
        config: SessionConfig,
        scene_config: SceneConfig,
        ik: SpoonIK | None = None,
        limits: WorkspaceLimits | None = None,
    ) -> None:
        self.config = config
        self.ik = ik or SpoonIK()
        self._limits = limits
        self.state = EpisodeState.IDLE
        self.auto_score: float | None = None  # frozen at stop, until saved or discarded
        self.last_auto_score: float | None = None  # of the last saved episode
        self.last_saved: Path | None = None
        self.review: EpisodeReview | None = None  # the stopped episode, in review
        self._recorder: EpisodeRecorder | None = None
        self._warning_log = DataWarningLog(config.warnings)
        self._ticks_per_check = 1
        self._build(scene_config)

    def _build(self, scene_config: SceneConfig) -> None:
        self.scene = build_scene(scene_config)
        self.station = SimStation(FeedingSim(self.scene), self.config.camera_hz)
        self.controller = TeleopController(
            self.station, self.ik, self._limits, BowlKeepOut.of_scene(self.scene)
        )
        self._checker = StateChecker(self.scene)
        ticks_per_check = self.station.control_hz / self.config.warnings.check_hz
        self._ticks_per_check = max(1, round(ticks_per_check))

    @property
    def scene_config(self) -> SceneConfig:
        return self.scene.config

    @property
    def recording_s(self) -> float:
        """Simulated time of the frames written so far (frozen in review)."""
        return self.frames_written / self.station.camera_hz

    @property
    def frames_written(self) -> int:
        if self.review is not None:
            return self.review.frame_count
        return 0 if self._recorder is None else self._recorder.frames_written

    @property
    def waiting_for_motion(self) -> bool:
        """Recording, with nothing written until the spoon first moves."""
        return self._recorder is not None and self._recorder.waiting_for_motion

    @property
    def recorded_frame_rgb(self) -> np.ndarray | None:
        """The newest frame of the episode being recorded (None when not recording)."""
        if self.state is not EpisodeState.RECORDING or self._recorder is None:
            return None
        return self._recorder.last_frame_rgb

    @property
    def recording_path(self) -> Path | None:
        """The file being written (partial until stopped) or reviewed; None when idle."""
        if self.review is not None:
            return self.review.path
        return None if self._recorder is None else self._recorder.path

    @property
    def active_warnings(self) -> list[DataWarning]:
        """What spoils the episode being recorded now; nothing when not recording."""
        if self.state is not EpisodeState.RECORDING:
            return []
        length = long_episode(self.recording_s, self.config.warnings)
        return self._warning_log.active() + ([] if length is None else [length])

    def reset(self, scene_config: SceneConfig | None = None) -> None:
        """Arm to the start pose, food settled; rebuild the scene when the conditions change.
        Refused while an episode is recording or in review."""
        self._require(EpisodeState.IDLE, "reset the scene")
        if scene_config is not None and scene_config != self.scene.config:
            self.station.close()
            self._build(scene_config)
        else:
            self.station.reset()
            self.controller.sync_to_station()

    def tick(self) -> None:
        """One control tick: the controller steps the station, the recorder samples it, and
        every few ticks the state is checked for what spoils the data."""
        self.controller.tick()
        if self.state is EpisodeState.RECORDING and self._recorder is not None:
            self._recorder.after_tick()
            ticks = round(self.station.time_s * self.station.control_hz)
            if ticks % self._ticks_per_check == 0:
                check = self._checker.check(self.station.sim.data)
                self._warning_log.add(self.station.time_s, check)

    def start(self, scene_config: SceneConfig | None = None) -> Path:
        """Reset the scene and start recording; returns the partial file's path."""
        self.reset(scene_config)
        name = self._episode_name()
        config = self.config
        self._recorder = EpisodeRecorder(
            self.station,
            RecorderConfig(config.folder, name, config.operator, lead_in_s=config.lead_in_s),
        )
        self._recorder.after_tick()
        self._warning_log = DataWarningLog(config.warnings)
        self.state = EpisodeState.RECORDING
        self.auto_score = None
        return self._recorder.path

    def stop(self) -> float:
        """Stop sampling, freeze the automatic score of the food state now, close the file
        with it and open it for review."""
        self._require(EpisodeState.RECORDING, "stop")
        assert self._recorder is not None
        score = self.station.ground_truth().success_score
        self._warning_log.add(self.station.time_s, self._checker.check(self.station.sim.data))
        recorder, self._recorder = self._recorder, None
        path = recorder.finish(Outcome(score))
        joints_rad = np.array(recorder.joints_written_rad)
        camera_hz = self.station.camera_hz
        first_frame_index = recorder.first_frame_index or 0
        self.review = EpisodeReview(
            path,
            score,
            default_frames_kept(joints_rad, camera_hz, self.config.tail_kept_s),
            frame_warnings(
                self._warning_log.warnings(), first_frame_index, len(joints_rad), camera_hz
            ),
        )
        self.auto_score = score
        self.state = EpisodeState.REVIEW
        return score

    def save(self, score_override: float | None = None) -> Path:
        """Keep the reviewed episode: its frames kept, its frozen score, the override if any.
        The file is rewritten (`trim_recording`) unless it keeps every frame unchanged."""
        self._require(EpisodeState.REVIEW, "save")
        review = self.review
        assert review is not None and self.auto_score is not None
        review.close()
        kept = review.kept
        if kept.count != review.frame_count or score_override is not None:
            outcome = Outcome(self.auto_score, score_override)
            trim_recording(review.path, kept.first, kept.last, outcome=outcome)
        self.review = None
        self.state = EpisodeState.IDLE
        self.last_saved, self.last_auto_score, self.auto_score = review.path, self.auto_score, None
        return review.path

    def discard(self) -> None:
        """Throw away the episode being recorded or reviewed (its file is deleted)."""
        if self._recorder is not None:
            self._recorder.discard()
            self._recorder = None
        elif self.review is not None:
            self.review.close()
            self.review.path.unlink(missing_ok=True)
            self.review = None
        else:
            raise RuntimeError("no episode to discard")
        self.auto_score = None
        self.state = EpisodeState.IDLE

    def rerecord(self, scene_config: SceneConfig | None = None) -> Path:
        """Discard the current episode, if any, and start a fresh one."""
        if self.state is not EpisodeState.IDLE:
            self.discard()
        return self.start(scene_config)

    def close(self) -> None:
        """Discard an unsaved episode and close the station (on shutdown)."""
        if self.state is not EpisodeState.IDLE:
            self.discard()
        self.station.close()

    def _require(self, state: EpisodeState, action: str) -> None:
        if self.state is not state:
            raise RuntimeError(f"cannot {action} while {self.state.value}")

    def _episode_name(self) -> str:
        config = self.scene.config
        stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%S")
        base = f"teleop_{stamp}_{config.bowl}_{config.food}_{config.position}_seed{config.seed}"
        name, suffix = base, 1
        while any(
            path.exists()
            for path in (
                contract.recording_path(self.config.folder, name),
                contract.partial_path(self.config.folder, name),
            )
        ):
            suffix += 1
            name = f"{base}_{suffix}"
        return name
