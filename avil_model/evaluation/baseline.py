"""The paper's baseline: detect the bowl, go to its centroid, turn wrist 2, lift.

As the paper describes it: the bowl's box centroid in the image is mapped to robot
coordinates; the spoon moves there in a straight line at one fixed height and orientation
(no path planning, so it can hit the rim, as at the paper's P2); wrist 2 turns by -0.6 rad
to scoop; the arm lifts. One setting for every bowl, food and position.

The box comes from a `BowlDetector`. In simulation it is `SimBowlDetector`, the station's
exact ground-truth box of the bowl where it stands now: the baseline's best case. The
centroid pixel's ray, through the station's camera intrinsics and pose, is intersected with
the table plane raised to a typical bowl's half height (`plane_height_m`), the calibration
a depth camera gives the real setup implicitly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from avil_model.evaluation.rollout import Observation
from collector.recording.contract import JOINT_NAMES
from collector.recording.types import BoxPx, CameraIntrinsics
from collector.sim.cup_frame import cup_rotation_along
from collector.sim.ik import SpoonIK
from collector.station import Station, StationDescription

_WRIST_2 = JOINT_NAMES.index("wrist_2_joint")


class BowlDetector(Protocol):
    """Finds the bowl's box in a camera image."""

    needs_camera: bool  # False: `detect` is given no image

    def detect(self, rgb: np.ndarray | None) -> BoxPx | None:
        """The bowl's box in `rgb` (H, W, 3) uint8; None when no bowl is seen."""


class SimBowlDetector:
    """The exact box of the bowl from the station's ground truth (a simulation's, from the
    bowl's geometry at its pose now): no image needed."""

    needs_camera = False

    def __init__(self, station: Station) -> None:
        self.station = station

    def detect(self, rgb: np.ndarray | None) -> BoxPx | None:
        truth = self.station.ground_truth()
        return None if truth is None else truth.bowl_box


@dataclass(frozen=True)
class BaselineConfig:
    """The handcrafted motion; never tuned per condition."""

    scoop_height_m: float = 0.025  # cup centre above the table top during the move
    tool_heading_xy: tuple[float, float] = (1.0, 0.0)  # cup tip direction: wrist 2 pitches it
    tool_pitch_rad: float = np.deg2rad(30.0)  # cup tip down
    wrist_2_turn_rad: float = -0.6  # the paper's scooping rotation
    lift_m: float = 0.15
    plane_height_m: float = 0.03  # height of the plane the centroid ray is cut with
    orient_s: float = 1.0
    move_s: float = 2.5
    pause_s: float = 0.4  # let the arm arrive before turning
    turn_s: float = 1.0
    lift_s: float = 1.5


def box_centroid_on_plane_m(
    box: BoxPx, camera: CameraIntrinsics, T_world_cam: np.ndarray, plane_height_m: float
) -> np.ndarray:
    """World (x, y) where the camera ray through the box centroid meets the plane z = height."""
    u, v = box.centre_px
    ray_cam = np.array([(u - camera.cx_px) / camera.fx_px, (v - camera.cy_px) / camera.fy_px, 1.0])
    rotation, origin = T_world_cam[:3, :3], T_world_cam[:3, 3]
    ray_world = rotation @ ray_cam
    distance = (plane_height_m - origin[2]) / ray_world[2]
    return (origin + distance * ray_world)[:2]


class BaselinePolicy:
    """Detector plus handcrafted scoop, stepped at the camera rate. The arm holds its start
    pose until the detector sees the bowl; the motion's clock starts at that frame."""

    def __init__(self, detector: BowlDetector, config: BaselineConfig | None = None) -> None:
        self.detector = detector
        self.config = config or BaselineConfig()
        self.needs_camera = detector.needs_camera
        self._ik = SpoonIK()

    def start(self, station: StationDescription, joint_targets_rad: np.ndarray) -> None:
        self._station = station
        self.frame_period_s = 1.0 / station.camera_hz
        self._target_rad = np.array(joint_targets_rad, dtype=float)
        self._start_pos_m, _ = self._ik.site_pose(self._target_rad)
        self._rotation = cup_rotation_along(
            np.array(self.config.tool_heading_xy), self.config.tool_pitch_rad
        )
        self._goal_m: np.ndarray | None = None
        self._first_frame = 0  # of the motion: the frame the bowl was found at
        self._turn_start_rad: np.ndarray | None = None
        self._lift_start: tuple[np.ndarray, np.ndarray] | None = None

    def act(self, observation: Observation) -> np.ndarray:
        config = self.config
        if self._goal_m is None:
            box = self.detector.detect(observation.rgb)
            if box is None:
                return self._target_rad
            goal_xy = box_centroid_on_plane_m(
                box, self._station.camera, self._station.T_world_cam, config.plane_height_m
            )
            self._goal_m = np.array([goal_xy[0], goal_xy[1], config.scoop_height_m])
            self._first_frame = observation.frame_index
        time_s = (observation.frame_index - self._first_frame + 1) * self.frame_period_s
        move_end_s = config.orient_s + config.move_s + config.pause_s
        turn_end_s = move_end_s + config.turn_s
        if time_s <= move_end_s:
            fraction = np.clip((time_s - config.orient_s) / config.move_s, 0.0, 1.0)
            position = self._start_pos_m + (self._goal_m - self._start_pos_m) * fraction
            self._target_rad = self._ik.solve(
                self._target_rad, position, self._rotation, self.frame_period_s
            )
        elif time_s <= turn_end_s:
            if self._turn_start_rad is None:
                self._turn_start_rad = self._target_rad.copy()
            fraction = (time_s - move_end_s) / config.turn_s
            self._target_rad = self._turn_start_rad.copy()
            self._target_rad[_WRIST_2] += config.wrist_2_turn_rad * fraction
        else:
            if self._lift_start is None:
                self._lift_start = self._ik.site_pose(self._target_rad)
            start_pos, rotation = self._lift_start
            fraction = min((time_s - turn_end_s) / config.lift_s, 1.0)
            position = start_pos + np.array([0.0, 0.0, config.lift_m * fraction])
            self._target_rad = self._ik.solve(
                self._target_rad, position, rotation, self.frame_period_s
            )
        return self._target_rad
