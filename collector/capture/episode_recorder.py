"""`EpisodeRecorder`: record a running `FeedingSim` into one episode file.

Whoever drives the arm (the scripted expert, the browser teleop) calls `after_tick()` once
the episode starts and after every `sim.step`. Every `ticks_per_frame`-th tick the recorder
snapshots the state at that exact simulated time and hands it to the camera worker; frames
are written in order as they come back, with the joints, spoon tip, food state and bowl box
of that same instant. Frame k is therefore at exactly k / camera_hz seconds of simulation
time, whatever the wall clock does.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from collector.recording.contract import DEFAULT_CAMERA_HZ
from collector.recording.types import Outcome, SpoonTipPose
from collector.recording.writer import EpisodeWriter, EpisodeWriterConfig
from collector.sim.bowl_box import bowl_box_px
from collector.sim.camera_worker import CameraWorker, RenderedFrame
from collector.sim.feeding_sim import FeedingSim
from collector.sim.food_state import food_state, success_score


@dataclass(frozen=True)
class RecorderConfig:
    """Where the episode goes and how it is sampled."""

    folder: Path  # the recordings folder
    name: str  # file name without suffix
    operator: str  # a person's name, or "expert:<name>"
    camera_hz: float = DEFAULT_CAMERA_HZ  # must divide the control rate
    jpeg_quality: int = 90  # 0-100


class EpisodeRecorder:
    """Camera frames and joint states of one episode, written as the simulation runs."""

    def __init__(self, sim: FeedingSim, config: RecorderConfig) -> None:
        scene = sim.scene
        ratio = scene.config.control_rate_hz / config.camera_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"camera_hz {config.camera_hz} must divide control_rate_hz "
                f"{scene.config.control_rate_hz}"
            )
        self.sim = sim
        self.ticks_per_frame = round(ratio)
        self._first_tick = sim.ticks
        self._bowl_box = bowl_box_px(scene)
        self._writer = EpisodeWriter(
            EpisodeWriterConfig(
                folder=config.folder,
                name=config.name,
                operator=config.operator,
                scene_config=scene.config.to_dict(),
                camera=scene.intrinsics,
                camera_hz=config.camera_hz,
                control_hz=scene.config.control_rate_hz,
                jpeg_quality=config.jpeg_quality,
            )
        )
        self._camera = CameraWorker(scene)
        self._frames_submitted = 0
        self.last_frame_rgb: np.ndarray | None = None  # the newest frame written, for display

    @property
    def frames_written(self) -> int:
        return self._writer.frame_count

    @property
    def frames_submitted(self) -> int:
        return self._frames_submitted

    @property
    def path(self) -> Path:
        """The file being written (the partial file until `finish`)."""
        return self._writer.partial_path

    def after_tick(self) -> None:
        """Capture a frame if this tick falls on the camera's grid; write finished frames."""
        elapsed_ticks = self.sim.ticks - self._first_tick
        if elapsed_ticks % self.ticks_per_frame == 0:
            self._camera.submit(elapsed_ticks // self.ticks_per_frame, self.sim.data)
            self._frames_submitted += 1
        self._write(self._camera.ready())

    def finish(self, outcome: Outcome | None = None) -> Path:
        """Write every pending frame and close the file; `outcome` defaults to the score of
        the food state now."""
        self._write(self._camera.drain())
        self._camera.close()
        if outcome is None:
            outcome = Outcome(success_score(self.sim.food_state(), self.sim.scene.config.score))
        return self._writer.close(outcome)

    def discard(self) -> None:
        """Stop recording and delete the episode's file."""
        self._camera.close()
        self._writer.close(None).unlink(missing_ok=True)

    def _write(self, frames: list[RenderedFrame]) -> None:
        scene = self.sim.scene
        for frame in frames:
            food_xyz = frame.qpos[scene.food_qpos_adr[:, None] + range(3)].reshape(-1, 3)
            self._writer.write_frame(
                frame.frame_index,
                rgb=frame.rgb,
                joint_positions_rad=frame.qpos[scene.joint_qpos_adr],
                bowl_box=self._bowl_box,
                spoon_tip=SpoonTipPose.from_rotation(frame.tip_pos_m, frame.tip_rot),
                food_state=food_state(scene, food_xyz, frame.cup_pos_m, frame.cup_rot),
            )
            self.last_frame_rgb = frame.rgb
