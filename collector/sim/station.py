"""`SimStation`: a `FeedingSim` and its scene camera as a feeding station.

It has the members of `collector.station.Station` (structurally: the simulation does not
import the seam). Requested frames are rendered by a `CameraWorker` on a second thread from
a snapshot of the state at the tick they were requested at, while the physics goes on;
`capture_frame` renders in the caller's thread. The worker starts with the first request
and the caller's camera with the first capture: a station nobody looks at renders nothing.

Ground truth is exact: the box of the bowl where it stands, the spoon tip, the food state,
the cup's height and the arm's contacts with the bowl. A frame's is that of the state it
shows (its snapshot, posed); `ground_truth()` reads the physics as it stands, whose body
poses are those at the start of its last physics step, as `FeedingSim.tip_pose` and
`food_state` read them.
Contacts are not part of a snapshot, so a frame's `touches_bowl` is read from the physics
when the frame is requested.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from collector.recording import contract
from collector.recording.types import BoxPx, CameraIntrinsics, FoodState, SpoonTipPose
from collector.sim.bowl import rim_height_m
from collector.sim.bowl_box import bowl_box_px
from collector.sim.camera_worker import CameraWorker, RenderedFrame
from collector.sim.feeding_sim import FeedingSim
from collector.sim.food_state import food_state, success_score
from collector.sim.render import SceneCamera, pose_at


@dataclass(frozen=True)
class SimGroundTruth:
    """The simulation's exact values at one instant (`collector.station.GroundTruth`)."""

    bowl_box: BoxPx | None
    spoon_tip: SpoonTipPose
    food_state: FoodState
    cup_height_m: float  # the spoon cup body's origin, world z
    rim_height_m: float
    touches_bowl: bool  # contacts of the last physics step
    success_score: float


@dataclass(frozen=True)
class SimCameraFrame:
    """A rendered frame of the scene camera (`collector.station.CameraFrame`)."""

    frame_index: int
    time_s: float  # simulated
    rgb: np.ndarray
    joint_positions_rad: np.ndarray
    ground_truth: SimGroundTruth


class SimStation:
    """Steps `sim` with joint targets, renders its camera, knows its ground truth."""

    def __init__(self, sim: FeedingSim, camera_hz: float = contract.DEFAULT_CAMERA_HZ) -> None:
        if camera_hz <= 0:
            raise ValueError(f"camera_hz must be > 0, got {camera_hz}")
        self.sim = sim
        self.scene = sim.scene
        self._camera_hz = camera_hz
        self._rim_height_m = rim_height_m(self.scene.bowl)
        self._worker: CameraWorker | None = None  # started by the first request
        self._requested: deque[tuple[float, bool]] = deque()  # (time_s, touches) in order
        self._capture: tuple[SceneCamera, mujoco.MjData] | None = None  # by the first capture

    @property
    def camera(self) -> CameraIntrinsics:
        return self.scene.intrinsics

    @property
    def T_world_cam(self) -> np.ndarray:
        return self.scene.T_world_cam.copy()

    @property
    def camera_hz(self) -> float:
        return self._camera_hz

    @property
    def control_hz(self) -> float:
        return self.scene.config.control_rate_hz

    @property
    def conditions(self) -> dict[str, Any]:
        """The scene config, and where the bowl stands after its placement jitter."""
        placed_xy_m = [float(value) for value in self.scene.bowl_xy_m]
        return {**self.scene.config.to_dict(), contract.SCENE_KEY_PLACED_BOWL_XY: placed_xy_m}

    @property
    def time_s(self) -> float:
        return self.sim.time_s

    @property
    def joint_positions_rad(self) -> np.ndarray:
        return self.sim.joint_positions_rad

    @property
    def joint_targets_rad(self) -> np.ndarray:
        return self.sim.joint_targets_rad

    def reset(self) -> None:
        """The arm at its start pose over a settled heap of food (`FeedingSim.reset`)."""
        if self._worker is not None:
            self._worker.drain()
        self._requested.clear()
        self.sim.reset()

    def step(
        self, joint_targets_rad: np.ndarray, disturbance_rad: np.ndarray | None = None
    ) -> None:
        self.sim.step(joint_targets_rad, disturbance_rad)

    def request_frame(self, frame_index: int) -> None:
        if self._worker is None:
            self._worker = CameraWorker(self.scene)
        self._requested.append((self.sim.time_s, self.sim.spoon_or_arm_touches_bowl()))
        self._worker.submit(frame_index, self.sim.data)

    def ready_frames(self) -> list[SimCameraFrame]:
        return [] if self._worker is None else self._frames(self._worker.ready())

    def wait_for_frames(self) -> list[SimCameraFrame]:
        return [] if self._worker is None else self._frames(self._worker.drain())

    def capture_frame(self, frame_index: int) -> SimCameraFrame:
        scene = self.scene
        if self._capture is None:
            self._capture = SceneCamera(scene), mujoco.MjData(scene.model)
        camera, snapshot = self._capture
        pose_at(scene.model, snapshot, self.sim.data.qpos)
        rgb = camera.render_rgb(snapshot)
        return SimCameraFrame(
            frame_index=frame_index,
            time_s=self.sim.time_s,
            rgb=rgb,
            joint_positions_rad=snapshot.qpos[scene.joint_qpos_adr],
            ground_truth=self._truth_of(snapshot, self.sim.spoon_or_arm_touches_bowl()),
        )

    def ground_truth(self) -> SimGroundTruth:
        return self._truth_of(self.sim.data, self.sim.spoon_or_arm_touches_bowl())

    def close(self) -> None:
        if self._worker is not None:
            self._worker.close()
            self._worker = None
        self._requested.clear()
        if self._capture is not None:
            self._capture[0].close()
            self._capture = None

    def __enter__(self) -> SimStation:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def _frames(self, rendered: list[RenderedFrame]) -> list[SimCameraFrame]:
        frames = []
        for frame in rendered:
            time_s, touches = self._requested.popleft()
            frames.append(
                SimCameraFrame(
                    frame_index=frame.frame_index,
                    time_s=time_s,
                    rgb=frame.rgb,
                    joint_positions_rad=frame.qpos[self.scene.joint_qpos_adr],
                    ground_truth=self._truth(
                        frame.qpos,
                        frame.tip_pos_m,
                        frame.tip_rot,
                        frame.cup_pos_m,
                        frame.cup_rot,
                        touches,
                    ),
                )
            )
        return frames

    def _truth_of(self, data: mujoco.MjData, touches_bowl: bool) -> SimGroundTruth:
        """Ground truth of the posed state in `data`."""
        tip, cup = self.scene.tip_site_id, self.scene.cup_body_id
        return self._truth(
            data.qpos,
            data.site_xpos[tip],
            data.site_xmat[tip].reshape(3, 3),
            data.xpos[cup],
            data.xmat[cup].reshape(3, 3),
            touches_bowl,
        )

    def _truth(
        self,
        qpos: np.ndarray,
        tip_pos_m: np.ndarray,
        tip_rot: np.ndarray,
        cup_pos_m: np.ndarray,
        cup_rot: np.ndarray,
        touches_bowl: bool,
    ) -> SimGroundTruth:
        """Ground truth of the state `qpos` with the tip and cup poses it puts them at."""
        scene = self.scene
        food_xyz_m = qpos[scene.food_qpos_adr[:, None] + np.arange(3)].reshape(-1, 3)
        T_world_bowl = scene.T_world_bowl(qpos)
        state = food_state(scene, food_xyz_m, cup_pos_m, cup_rot, T_world_bowl)
        return SimGroundTruth(
            bowl_box=bowl_box_px(scene, T_world_bowl),
            spoon_tip=SpoonTipPose.from_rotation(tip_pos_m, tip_rot),
            food_state=state,
            cup_height_m=float(cup_pos_m[2]),
            rim_height_m=self._rim_height_m,
            touches_bowl=touches_bowl,
            success_score=success_score(state, scene.config.score),
        )
