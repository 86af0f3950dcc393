"""`TeleopSession`: the simulated station, the arm under teleop, and the episode recorded.

Everything the page controls happens here, with no browser involved, one call at a time
from the simulation loop's thread. An episode goes IDLE → RECORDING → REVIEW, then SAVED
(back to IDLE) or discarded. Starting always resets the scene first, so every demo begins
like the paper's: the arm at its start pose over a settled heap of food. Stopping freezes the
automatic score of that instant; saving writes it with the operator's override, if any.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from collector.capture.episode_recorder import EpisodeRecorder, RecorderConfig
from collector.recording import contract
from collector.recording.contract import DEFAULT_CAMERA_HZ
from collector.recording.types import Outcome
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from collector.teleop.controller import TeleopController
from collector.teleop.limits import BowlKeepOut, WorkspaceLimits


class EpisodeState(enum.Enum):
    IDLE = "idle"
    RECORDING = "recording"
    REVIEW = "review"  # stopped, score frozen, waiting for save or discard


@dataclass(frozen=True)
class SessionConfig:
    """Where episodes go and who records them."""

    folder: Path = contract.DEFAULT_RECORDINGS_DIR
    operator: str = "operator"  # a person's name, written into every recording
    camera_hz: float = DEFAULT_CAMERA_HZ  # the simulated camera's rate, recorded


class TeleopSession:
    """One scene at a time as a `SimStation`, driven by a `TeleopController`, recorded on
    demand. Everything but building the station goes through the station's protocol."""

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
        self._recorder: EpisodeRecorder | None = None
        self._recording_start_tick = 0
        self._build(scene_config)

    def _build(self, scene_config: SceneConfig) -> None:
        self.scene = build_scene(scene_config)
        self.station = SimStation(FeedingSim(self.scene), self.config.camera_hz)
        self.controller = TeleopController(
            self.station, self.ik, self._limits, BowlKeepOut.of_scene(self.scene)
        )

    @property
    def scene_config(self) -> SceneConfig:
        return self.scene.config

    @property
    def recording_s(self) -> float:
        """Simulated time recorded so far (frozen in review)."""
        if self._recorder is None:
            return 0.0
        return self._recorder.frames_requested / self.station.camera_hz

    @property
    def frames_written(self) -> int:
        return 0 if self._recorder is None else self._recorder.frames_written

    @property
    def recorded_frame_rgb(self) -> np.ndarray | None:
        """The newest frame of the episode being recorded (None when not recording)."""
        if self.state is not EpisodeState.RECORDING or self._recorder is None:
            return None
        return self._recorder.last_frame_rgb

    @property
    def recording_path(self) -> Path | None:
        """The file being written (partial until saved)."""
        return None if self._recorder is None else self._recorder.path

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
        """One control tick: the controller steps the station, the recorder samples it."""
        self.controller.tick()
        if self.state is EpisodeState.RECORDING and self._recorder is not None:
            self._recorder.after_tick()

    def start(self, scene_config: SceneConfig | None = None) -> Path:
        """Reset the scene and start recording; returns the partial file's path."""
        self.reset(scene_config)
        name = self._episode_name()
        self._recorder = EpisodeRecorder(
            self.station, RecorderConfig(self.config.folder, name, self.config.operator)
        )
        self._recorder.after_tick()
        self.state = EpisodeState.RECORDING
        self.auto_score = None
        return self._recorder.path

    def stop(self) -> float:
        """Stop sampling and freeze the automatic score of the food state now."""
        self._require(EpisodeState.RECORDING, "stop")
        self.auto_score = self.station.ground_truth().success_score
        self.state = EpisodeState.REVIEW
        return self.auto_score

    def save(self, score_override: float | None = None) -> Path:
        """Write the stopped episode with its frozen score and the override, if any."""
        self._require(EpisodeState.REVIEW, "save")
        assert self._recorder is not None and self.auto_score is not None
        path = self._recorder.finish(Outcome(self.auto_score, score_override))
        self._recorder = None
        self.state = EpisodeState.IDLE
        self.last_saved, self.last_auto_score, self.auto_score = path, self.auto_score, None
        return path

    def discard(self) -> None:
        """Throw away the episode being recorded or reviewed (its file is deleted)."""
        if self._recorder is None:
            raise RuntimeError("no episode to discard")
        self._recorder.discard()
        self._recorder = None
        self.auto_score = None
        self.state = EpisodeState.IDLE

    def rerecord(self, scene_config: SceneConfig | None = None) -> Path:
        """Discard the current episode, if any, and start a fresh one."""
        if self._recorder is not None:
            self.discard()
        return self.start(scene_config)

    def close(self) -> None:
        """Discard an unsaved episode and close the station (on shutdown)."""
        if self._recorder is not None:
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
