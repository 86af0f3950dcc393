"""Warnings about what a demonstration will teach, from the simulation's ground truth.

Three things spoil a demonstration for training without showing in its score:

- the bowl hidden from the recorded camera for more than a moment (the wrist in front of it
  during the tilt): the policy learns from the image, and stage 1 finds the bowl in it. The
  bowl counts as hidden when more than `bowl_hidden_share` of points spread over its rim and
  its floor cannot be seen from the camera: a ray from the camera to the point meets
  something other than the bowl and the food first (the arm, the spoon, a distractor), or the
  point is outside the image;
- an episode far longer than a scoop: the idle or searching part teaches nothing useful;
- the arm at a joint limit (a joint within `joint_limit_margin_rad` of its range) or near a
  singularity: the smallest singular value of the cup centre's Jacobian, its position rows
  scaled by 1 / `JACOBIAN_LENGTH_M` so metres and radians weigh alike, below
  `min_singular_value`. There the IK slows the cup or swings a joint fast, motions a policy
  then copies.

`StateChecker.check` measures one MuJoCo state; `DataWarningLog` turns the checks of an
episode, in simulated time, into the warnings shown while recording and in review;
`long_episode` is the warning of an episode's length.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import mujoco
import numpy as np

from collector.recording.contract import JOINT_NAMES
from collector.sim.bowl import floor_thickness_m, rim_height_m
from collector.sim.camera import project_points
from collector.sim.scene import Scene
from collector.sim.spoon import CUP_CENTER_SITE

JACOBIAN_LENGTH_M = 0.5
"""The UR5e's upper arm and forearm are ~0.4 m each: a 1 rad turn of the shoulder moves the
cup about this far, so position rows in m and orientation rows in rad compare at this scale."""
_VISIBLE_GEOM_GROUPS = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)  # those renders draw
_RIM_POINTS = 24
_FLOOR_POINTS = 12


class WarningKind(enum.Enum):
    BOWL_HIDDEN = "bowl hidden from the camera"
    LONG_EPISODE = "episode far longer than a scoop"
    JOINT_LIMIT = "arm at a joint limit"
    SINGULARITY = "arm near a singularity"


@dataclass(frozen=True)
class WarningThresholds:
    """When a check becomes a warning."""

    bowl_hidden_share: float = 0.5  # of the bowl's points that the camera cannot see
    bowl_hidden_s: float = 0.5  # hidden longer than this (simulated): more than a moment
    long_episode_s: float = 60.0  # a teleoperated scoop takes well under a minute
    joint_limit_margin_rad: float = 0.05  # ~3° from the end of a joint's range
    # The start pose has ~0.4; 0.05 is wrist 2 within ~6° of 0 (wrists 1 and 3 in line) or
    # the elbow within ~9° of straight.
    min_singular_value: float = 0.05
    check_hz: float = 10.0  # checks per simulated second while recording

    def __post_init__(self) -> None:
        if not 0.0 < self.bowl_hidden_share <= 1.0:
            raise ValueError(f"bowl_hidden_share must be in (0, 1], got {self.bowl_hidden_share}")
        if min(self.bowl_hidden_s, self.long_episode_s, self.joint_limit_margin_rad) < 0:
            raise ValueError("warning thresholds in s and rad must be >= 0")
        if self.check_hz <= 0:
            raise ValueError(f"check_hz must be > 0, got {self.check_hz:g}")


@dataclass(frozen=True)
class StateCheck:
    """What one state shows of the things a warning is about."""

    bowl_hidden_share: float  # of the bowl's points, 0 (all seen) to 1
    joint_limit_margin_rad: float  # of the joint nearest an end of its range
    nearest_limit_joint: str  # that joint's name
    min_singular_value: float  # of the scaled cup-centre Jacobian


@dataclass(frozen=True)
class DataWarning:
    """One stretch of an episode a warning is about, in simulated seconds since its start."""

    kind: WarningKind
    start_s: float
    end_s: float
    detail: str  # what exactly, for the page

    def describe(self) -> str:
        return f"{self.kind.value} {self.start_s:.1f}-{self.end_s:.1f} s ({self.detail})"


class StateChecker:
    """Measures `StateCheck`s of the states of one scene."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        model = scene.model
        self._joint_ids = np.array([model.joint(name).id for name in JOINT_NAMES])
        self._site_id = model.site(CUP_CENTER_SITE).id
        self._jacobian_position = np.zeros((3, model.nv))
        self._jacobian_rotation = np.zeros((3, model.nv))
        self._bowl_points_in_bowl = _bowl_points_m(scene)
        seen_bodies = {scene.bowl_body_id, *_food_body_ids(scene)}
        self._geom_shows_bowl = np.array(
            [int(model.geom_bodyid[geom]) in seen_bodies for geom in range(model.ngeom)]
        )
        self._hit_geom = np.zeros(1, dtype=np.int32)

    def check(self, data: mujoco.MjData) -> StateCheck:
        """The checks of the state in `data` (its positions computed, as after a step)."""
        margin_rad, joint = self._joint_limit_margin(data)
        return StateCheck(
            bowl_hidden_share=self.bowl_hidden_share(data),
            joint_limit_margin_rad=margin_rad,
            nearest_limit_joint=joint,
            min_singular_value=self._min_singular_value(data),
        )

    def bowl_hidden_share(self, data: mujoco.MjData) -> float:
        """The share of the bowl's points the scene camera cannot see."""
        scene, model = self.scene, self.scene.model
        T_world_bowl = scene.T_world_bowl(data.qpos)
        points = self._bowl_points_in_bowl @ T_world_bowl[:3, :3].T + T_world_bowl[:3, 3]
        camera_m = scene.T_world_cam[:3, 3]
        pixels, depth = project_points(points, scene.T_world_cam, scene.intrinsics)
        intrinsics = scene.intrinsics
        in_image = (
            (depth > 0)
            & (pixels[:, 0] >= 0)
            & (pixels[:, 0] < intrinsics.width_px)
            & (pixels[:, 1] >= 0)
            & (pixels[:, 1] < intrinsics.height_px)
        )
        hidden = 0
        for point, seen_in_image in zip(points, in_image, strict=True):
            if not seen_in_image:
                hidden += 1
                continue
            # The distance comes in units of the ray's vector: below 1, something stands
            # between the camera and the point.
            distance = mujoco.mj_ray(
                model, data, camera_m, point - camera_m, _VISIBLE_GEOM_GROUPS, 1, -1, self._hit_geom
            )
            geom = int(self._hit_geom[0])
            if 0 <= distance < 1.0 - 1e-6 and geom >= 0 and not self._geom_shows_bowl[geom]:
                hidden += 1
        return hidden / len(points)

    def _joint_limit_margin(self, data: mujoco.MjData) -> tuple[float, str]:
        model = self.scene.model
        q_rad = data.qpos[self.scene.joint_qpos_adr]
        low, high = model.jnt_range[self._joint_ids, 0], model.jnt_range[self._joint_ids, 1]
        margins = np.minimum(q_rad - low, high - q_rad)
        nearest = int(np.argmin(margins))
        return float(margins[nearest]), JOINT_NAMES[nearest]

    def _min_singular_value(self, data: mujoco.MjData) -> float:
        mujoco.mj_jacSite(
            self.scene.model, data, self._jacobian_position, self._jacobian_rotation, self._site_id
        )
        columns = self.scene.joint_dof_adr
        jacobian = np.vstack(
            [
                self._jacobian_position[:, columns] / JACOBIAN_LENGTH_M,
                self._jacobian_rotation[:, columns],
            ]
        )
        return float(np.linalg.svd(jacobian, compute_uv=False)[-1])


class DataWarningLog:
    """The checks of one episode, in order, as warnings: each kind's runs of checks that
    fail, a run of the bowl hidden only once it lasts longer than `bowl_hidden_s`."""

    def __init__(self, thresholds: WarningThresholds) -> None:
        self.thresholds = thresholds
        self._runs: dict[WarningKind, list[DataWarning]] = {
            kind: [] for kind in WarningKind if kind is not WarningKind.LONG_EPISODE
        }
        self._open: dict[WarningKind, DataWarning] = {}

    def add(self, time_s: float, check: StateCheck) -> None:
        """Add the check of the state at `time_s` (simulated, after the previous one's)."""
        limits = self.thresholds
        failing = {
            WarningKind.BOWL_HIDDEN: (
                check.bowl_hidden_share > limits.bowl_hidden_share,
                f"{check.bowl_hidden_share:.0%} of it out of sight",
            ),
            WarningKind.JOINT_LIMIT: (
                check.joint_limit_margin_rad < limits.joint_limit_margin_rad,
                f"{check.nearest_limit_joint} {np.rad2deg(check.joint_limit_margin_rad):.1f}° "
                "from its limit",
            ),
            WarningKind.SINGULARITY: (
                check.min_singular_value < limits.min_singular_value,
                f"smallest Jacobian singular value {check.min_singular_value:.3f}",
            ),
        }
        for kind, (fails, detail) in failing.items():
            run = self._open.get(kind)
            if fails:
                start_s = time_s if run is None else run.start_s
                self._open[kind] = DataWarning(kind, start_s, time_s, detail)
            elif run is not None:
                self._runs[kind].append(DataWarning(kind, run.start_s, time_s, run.detail))
                del self._open[kind]

    def active(self) -> list[DataWarning]:
        """The warnings that hold at the last check."""
        return [run for run in self._open.values() if self._counts(run)]

    def warnings(self) -> list[DataWarning]:
        """Every warning of the episode so far, by start time."""
        runs = [run for runs in self._runs.values() for run in runs]
        runs += list(self._open.values())
        return sorted((run for run in runs if self._counts(run)), key=lambda run: run.start_s)

    def _counts(self, run: DataWarning) -> bool:
        if run.kind is WarningKind.BOWL_HIDDEN:
            return run.end_s - run.start_s > self.thresholds.bowl_hidden_s
        return True


def long_episode(duration_s: float, thresholds: WarningThresholds) -> DataWarning | None:
    """The warning of an episode of `duration_s` (simulated) when that is over the limit."""
    limit_s = thresholds.long_episode_s
    if duration_s <= limit_s:
        return None
    detail = f"{duration_s:.0f} s, over {limit_s:g} s"
    return DataWarning(WarningKind.LONG_EPISODE, limit_s, duration_s, detail)


def _bowl_points_m(scene: Scene) -> np.ndarray:
    """Points in the bowl's frame: its rim, a ring on its floor and the floor's centre."""
    bowl = scene.bowl
    angles = np.linspace(0.0, 2 * np.pi, _RIM_POINTS, endpoint=False)
    rim = np.column_stack(
        [
            0.97 * bowl.top_radius_m * np.cos(angles),
            0.97 * bowl.top_radius_m * np.sin(angles),
            np.full(_RIM_POINTS, rim_height_m(bowl) - 0.002),
        ]
    )
    angles = np.linspace(0.0, 2 * np.pi, _FLOOR_POINTS, endpoint=False)
    floor_z_m = floor_thickness_m(bowl) + 0.003
    floor = np.column_stack(
        [
            0.6 * bowl.floor_radius_m * np.cos(angles),
            0.6 * bowl.floor_radius_m * np.sin(angles),
            np.full(_FLOOR_POINTS, floor_z_m),
        ]
    )
    return np.vstack([rim, floor, [[0.0, 0.0, floor_z_m]]])


def _food_body_ids(scene: Scene) -> list[int]:
    """The body of each food piece: the one its free joint moves."""
    model = scene.model
    joint_of_qpos = {int(model.jnt_qposadr[joint]): joint for joint in range(model.njnt)}
    return [int(model.jnt_bodyid[joint_of_qpos[int(adr)]]) for adr in scene.food_qpos_adr]
