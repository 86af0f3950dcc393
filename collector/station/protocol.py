"""`Station`: what a feeding station offers, simulated or real; `CameraFrame`, `GroundTruth`.

A station is an arm driven by joint position targets at a fixed control rate and a static
colour camera beside it. Whoever records, teleoperates or evaluates drives the arm one
control tick at a time (`step`) and asks the camera for frames. Frames are asynchronous:
`request_frame` captures the scene at this instant and returns at once, the image becomes
ready later (a simulation renders it on a second thread while the physics goes on; a real
camera delivers it), and `ready_frames` / `wait_for_frames` hand frames over oldest first.
`capture_frame` is the synchronous form, one frame now, for a loop that looks and then acts.

Ground truth is privileged: a simulation knows where every food piece is, a real station
does not. `ground_truth()` is None where the station cannot measure it, and so is a
frame's `ground_truth`.

These are structural protocols: an implementation (`collector.sim.station.SimStation`, a
station over a real arm and camera) needs no import of this package, only the same members.
Frames and ground truth are protocols for the same reason: each station has its own
dataclasses with these attributes. Values use `collector.recording.types`. Frames: the world
frame has its origin at the robot base, +z up; `T_world_cam` is the camera's optical frame
(x right, y down, z forward) in it.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from collector.recording.types import BoxPx, CameraIntrinsics, FoodState, SpoonTipPose


class GroundTruth(Protocol):
    """What a simulation knows at one instant and a real station cannot measure: the values a
    recording holds beside the image, and what a rollout needs to end and score a trial."""

    @property
    def bowl_box(self) -> BoxPx | None:
        """The bowl's box in the camera image; None when the bowl is out of view."""

    @property
    def spoon_tip(self) -> SpoonTipPose:
        """T_world_tip."""

    @property
    def food_state(self) -> FoodState:
        """Food pieces in the spoon, in the bowl, spilled and elsewhere."""

    @property
    def cup_height_m(self) -> float:
        """The spoon cup's height, world z."""

    @property
    def rim_height_m(self) -> float:
        """The bowl rim's height, world z: the cup is down in the bowl while below it."""

    @property
    def touches_bowl(self) -> bool:
        """Whether the arm or the spoon is in contact with the bowl."""

    @property
    def success_score(self) -> float:
        """The paper's score of `food_state`: 1 acquired and clean, 0.7 spilled, 0 failed."""


class CameraFrame(Protocol):
    """One camera image and the arm's joints at the instant it shows."""

    @property
    def frame_index(self) -> int:
        """The index it was requested with."""

    @property
    def time_s(self) -> float:
        """When the image was taken, on the station's clock (simulated time in simulation)."""

    @property
    def rgb(self) -> np.ndarray:
        """(H, W, 3) uint8 at the station camera's size."""

    @property
    def joint_positions_rad(self) -> np.ndarray:
        """(6,) measured joints at `time_s`, `contract.JOINT_NAMES` order."""

    @property
    def ground_truth(self) -> GroundTruth | None:
        """The ground truth at `time_s`, None where the station has none."""


@runtime_checkable
class Station(Protocol):
    """A feeding station: an arm stepped at `control_hz`, a camera at `camera_hz`."""

    @property
    def camera(self) -> CameraIntrinsics:
        """The colour camera's pinhole intrinsics."""

    @property
    def T_world_cam(self) -> np.ndarray:
        """4x4 pose of the camera's optical frame in the world (robot base) frame."""

    @property
    def camera_hz(self) -> float:
        """Camera frames per second of the station's clock."""

    @property
    def control_hz(self) -> float:
        """Control ticks (`step` calls) per second of the station's clock."""

    @property
    def conditions(self) -> dict[str, Any]:
        """The station's conditions, JSON-ready: a recording's scene config metadata."""

    @property
    def time_s(self) -> float:
        """Seconds of the station's clock since the last reset."""

    @property
    def joint_positions_rad(self) -> np.ndarray:
        """(6,) measured joints now, `contract.JOINT_NAMES` order."""

    @property
    def joint_targets_rad(self) -> np.ndarray:
        """(6,) the joint targets last sent (after a reset: the start pose)."""

    def reset(self) -> None:
        """Put the arm at its start pose and the scene at its start; the clock to 0. Frames
        requested before and not yet taken are dropped."""

    def step(
        self, joint_targets_rad: np.ndarray, disturbance_rad: np.ndarray | None = None
    ) -> None:
        """Drive the servos towards `joint_targets_rad` (6,) for one control tick; returns once
        the tick has passed. `disturbance_rad` (6,) is added to this tick's servo commands
        only: a push the servos then correct, not a target they follow."""

    def request_frame(self, frame_index: int) -> None:
        """Capture a camera frame of this instant, to be handed over by `ready_frames`; may
        block while earlier frames are still being produced, never skips one."""

    def ready_frames(self) -> list[CameraFrame]:
        """Requested frames that are ready and not yet taken, oldest first."""

    def wait_for_frames(self) -> list[CameraFrame]:
        """Wait for every requested frame; return those not yet taken, oldest first."""

    def capture_frame(self, frame_index: int) -> CameraFrame:
        """A camera frame of this instant, returned when it is ready."""

    def ground_truth(self) -> GroundTruth | None:
        """The ground truth now; None where the station cannot measure it."""

    def close(self) -> None:
        """Release the camera and the arm's connection; the station is not used after."""
