"""`ReplayStation`: a second feeding station, with no physics: it replays a recording.

The station's clock runs one control tick per `step`, at the recording's control rate; at
every instant the camera shows, and the arm measures, the recorded frame of that time (the
latest at or before it), with its recorded ground truth if the recording has any. Commands
are noted in `sent_targets_rad`, not followed: the arm moves as it was recorded. It reads
frames from the file on demand, like a camera delivering them, and never touches
`FeedingSim`; it knows the simulation's scene only through the recorded conditions (rim
height, camera pose, score thresholds), and it cannot know contacts: it never touches the
bowl.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from collector.recording.reader import Recording, open_recording
from collector.recording.types import BoxPx, CameraIntrinsics, FoodState, SpoonTipPose
from collector.sim.bowl import rim_height_m
from collector.sim.camera import T_world_optical
from collector.sim.food_state import success_score
from collector.sim.scene_config import SceneConfig


@dataclass(frozen=True)
class ReplayedTruth:
    bowl_box: BoxPx | None
    spoon_tip: SpoonTipPose
    food_state: FoodState
    cup_height_m: float  # the recorded spoon tip's height stands in for the cup's
    rim_height_m: float
    touches_bowl: bool
    success_score: float


@dataclass(frozen=True)
class ReplayedFrame:
    frame_index: int
    time_s: float
    rgb: np.ndarray
    joint_positions_rad: np.ndarray
    ground_truth: ReplayedTruth | None


class ReplayStation:
    """The recording at `path`, replayed on its own clock."""

    def __init__(self, path: Path) -> None:
        self._recording: Recording = open_recording(path)
        recording = self._recording
        self._scene = SceneConfig.from_dict(recording.scene_config)
        self._control_hz = recording.metadata.info.control_hz
        self._ticks_per_frame = round(self._control_hz / recording.camera_hz)
        self._rim_height_m = rim_height_m(self._scene.conditions.bowl(self._scene.bowl))
        self._queued: list[ReplayedFrame] = []
        self.reset()

    @property
    def camera(self) -> CameraIntrinsics:
        return self._recording.camera

    @property
    def T_world_cam(self) -> np.ndarray:
        return T_world_optical(self._scene.camera)

    @property
    def camera_hz(self) -> float:
        return self._recording.camera_hz

    @property
    def control_hz(self) -> float:
        return self._control_hz

    @property
    def conditions(self) -> dict[str, Any]:
        return self._recording.scene_config

    @property
    def time_s(self) -> float:
        return self._ticks / self._control_hz

    @property
    def joint_positions_rad(self) -> np.ndarray:
        return self._recording.joints(self._index_now()).copy()

    @property
    def joint_targets_rad(self) -> np.ndarray:
        return self._targets_rad.copy()

    def reset(self) -> None:
        self._ticks = 0
        self._queued.clear()
        self._targets_rad = self._recording.joints(0).copy()
        self.sent_targets_rad: list[np.ndarray] = []

    def step(
        self, joint_targets_rad: np.ndarray, disturbance_rad: np.ndarray | None = None
    ) -> None:
        self._targets_rad = np.array(joint_targets_rad, dtype=float)
        self.sent_targets_rad.append(self._targets_rad.copy())
        self._ticks += 1

    def request_frame(self, frame_index: int) -> None:
        self._queued.append(self.capture_frame(frame_index))

    def ready_frames(self) -> list[ReplayedFrame]:
        frames, self._queued = self._queued, []
        return frames

    def wait_for_frames(self) -> list[ReplayedFrame]:
        return self.ready_frames()

    def capture_frame(self, frame_index: int) -> ReplayedFrame:
        index = self._index_now()
        recording = self._recording
        return ReplayedFrame(
            frame_index=frame_index,
            time_s=(recording.timestamp_ns(index) - recording.timestamp_ns(0)) / 1e9,
            rgb=recording.frame_rgb(index),
            joint_positions_rad=recording.joints(index).copy(),
            ground_truth=self._truth(index),
        )

    def ground_truth(self) -> ReplayedTruth | None:
        return self._truth(self._index_now())

    def close(self) -> None:
        self._recording.close()

    def _index_now(self) -> int:
        index = self._ticks // self._ticks_per_frame
        if index >= len(self._recording):
            raise ValueError(
                f"{self._recording.path}: replayed past its last frame, at {self.time_s:.3f} s"
            )
        return index

    def _truth(self, index: int) -> ReplayedTruth | None:
        """The recorded ground truth; None for a recording that has none (a real station's)."""
        if not self._recording.ground_truth_topics:
            return None
        frame = self._recording.frame(index)
        return ReplayedTruth(
            bowl_box=frame.bowl_box,
            spoon_tip=frame.spoon_tip,
            food_state=frame.food_state,
            cup_height_m=frame.spoon_tip.position_m[2],
            rim_height_m=self._rim_height_m,
            touches_bowl=False,
            success_score=success_score(frame.food_state, self._scene.score),
        )
