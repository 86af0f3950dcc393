"""`TeleopController`: the operator's goal pose in, one physics control tick out.

Each tick the commanded cup pose moves towards the (clamped) goal at bounded speed
(`teleop_limits`), `SpoonIK` turns it into joint targets no faster than its joint speed
limit, and the station's `step` drives the position servos towards them, so the spoon
pushes and lifts food as a real arm would. A joint goal (the fine-adjustment sliders) takes over
until the next pose goal: the joints then move straight to it, speed-limited, and the
commanded pose follows them by forward kinematics.
"""

from __future__ import annotations

import numpy as np

from collector.sim.ik import SpoonIK
from collector.station import Station
from collector.teleop.limits import WorkspaceLimits, clamp_position, step_towards


class TeleopController:
    """Drives `station` towards the operator's goal: a cup-centre pose or a joint vector.
    `ik` is the station's arm: its MuJoCo model gives the joint range and the kinematics."""

    def __init__(
        self, station: Station, ik: SpoonIK, limits: WorkspaceLimits | None = None
    ) -> None:
        self.station = station
        self.ik = ik
        self.limits = limits or WorkspaceLimits()
        self.sync_to_station()

    def sync_to_station(self) -> None:
        """Make the command and the goal the pose of the station's joint targets (after a
        reset)."""
        self._command_pos_m, self._command_rot = self.ik.site_pose(self.station.joint_targets_rad)
        self._goal_pos_m, self._goal_rot = self._command_pos_m.copy(), self._command_rot.copy()
        self._joint_goal_rad: np.ndarray | None = None

    @property
    def goal_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The clamped goal: cup-centre position (m) and 3x3 rotation, world frame."""
        return self._goal_pos_m.copy(), self._goal_rot.copy()

    @property
    def command_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The pose the IK aims at this tick, on its way to the goal."""
        return self._command_pos_m.copy(), self._command_rot.copy()

    @property
    def joint_goal_active(self) -> bool:
        """Whether a joint goal (the sliders) drives the arm instead of a pose goal."""
        return self._joint_goal_rad is not None

    def set_goal_pose(self, pos_m: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """Aim at a cup-centre pose; returns the goal position after clamping."""
        self._goal_pos_m = clamp_position(pos_m, self.limits)
        self._goal_rot = np.asarray(rot, dtype=float).copy()
        self._joint_goal_rad = None
        return self._goal_pos_m.copy()

    def set_joint_goal(self, q_rad: np.ndarray) -> None:
        """Aim at a joint vector (JOINT_NAMES order); clipped to the arm's joint range."""
        model = self.ik.model
        low, high = model.jnt_range[: model.nq, 0], model.jnt_range[: model.nq, 1]
        self._joint_goal_rad = np.clip(np.asarray(q_rad, dtype=float), low, high)

    def tick(self) -> np.ndarray:
        """Step the station one control tick towards the goal; returns the joint targets."""
        dt_s = 1.0 / self.station.control_hz
        q_previous = self.station.joint_targets_rad
        if self._joint_goal_rad is None:
            self._command_pos_m, self._command_rot = step_towards(
                self._command_pos_m,
                self._command_rot,
                self._goal_pos_m,
                self._goal_rot,
                dt_s,
                self.limits,
            )
            q_target = self.ik.solve(q_previous, self._command_pos_m, self._command_rot, dt_s)
        else:
            max_step_rad = self.ik.config.max_joint_speed_rad_s * dt_s
            q_target = q_previous + np.clip(
                self._joint_goal_rad - q_previous, -max_step_rad, max_step_rad
            )
            self._command_pos_m, self._command_rot = self.ik.site_pose(q_target)
            self._goal_pos_m, self._goal_rot = self._command_pos_m, self._command_rot
        self.station.step(q_target)
        return q_target
