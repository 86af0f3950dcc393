"""`TeleopController`: the operator's goal pose in, one physics control tick out.

Each tick the commanded cup pose moves towards the (clamped) goal at bounded speed
(`collector.teleop.limits`), kept out of the bowl's wall (moved onto its surface: at most one
step more where the wall meets the plane above the rim), `SpoonIK` turns it into joint
targets no faster than its joint speed limit, and the station's `step` drives the position
servos towards them, so the spoon pushes and lifts food as a real arm would.

A step that would take the arm into another IK branch (through a singularity: the wrist
flipping, the arm straightening) is not taken: the arm holds, the command and the goal
become the pose it holds (its joint targets' forward kinematics), and `hold_reason` says why
until a later goal moves it again. A joint goal (the fine-adjustment sliders) takes over
until the next pose goal: the joints then move straight to it, speed-limited, and the
commanded pose follows them by forward kinematics.

Jog steps queue (`queue_goal_pose`): each is a goal of its own, reached in order at the speed
it was queued with, and the next one becomes the goal in the tick the command reaches the
last, so a run of steps is one motion without stops and never cuts a corner between two
axes. A pose goal from the handles or a joint goal drops the queue.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from collector.sim.cup_frame import cup_angles
from collector.sim.ik import SpoonIK
from collector.station import Station
from collector.teleop.limits import (
    BowlKeepOut,
    WorkspaceLimits,
    angles_violation,
    clamp_position,
    clamp_rotation,
    position_violation,
    step_towards,
    turn_rad,
)

_MOVED_M = 1e-6  # a command step at least this long (or turn, in rad) ends a hold
_MOVED_RAD = 1e-6
_REACHED_M = 1e-7  # the command is at its goal within this (and within `_REACHED_RAD`)
_REACHED_RAD = 1e-6


@dataclass(frozen=True)
class _QueuedGoal:
    pos_m: np.ndarray
    rot: np.ndarray
    limits: WorkspaceLimits  # the workspace, with the speeds it is reached at


def _travel_s(
    pos_m: np.ndarray,
    rot: np.ndarray,
    to_pos_m: np.ndarray,
    to_rot: np.ndarray,
    limits: WorkspaceLimits,
) -> float:
    """How long the command takes from one pose to another at `limits`' speeds."""
    return max(
        float(np.linalg.norm(np.asarray(to_pos_m) - pos_m)) / limits.max_speed_m_s,
        turn_rad(rot, to_rot) / limits.max_angular_speed_rad_s,
    )


class TeleopController:
    """Drives `station` towards the operator's goal: a cup-centre pose or a joint vector.
    `ik` is the station's arm: its MuJoCo model gives the joint range and the kinematics;
    `bowl`, when given, keeps the cup out of the bowl's wall and floor."""

    def __init__(
        self,
        station: Station,
        ik: SpoonIK,
        limits: WorkspaceLimits | None = None,
        bowl: BowlKeepOut | None = None,
    ) -> None:
        self.station = station
        self.ik = ik
        self.limits = limits or WorkspaceLimits()
        self.bowl = bowl
        self.sync_to_station()

    def sync_to_station(self) -> None:
        """Make the command and the goal the pose of the station's joint targets (after a
        reset)."""
        self._command_pos_m, self._command_rot = self.ik.site_pose(self.station.joint_targets_rad)
        self._goal_pos_m, self._goal_rot = self._command_pos_m.copy(), self._command_rot.copy()
        self._joint_goal_rad: np.ndarray | None = None
        self._hold_reason: str | None = None
        self._drop_queue()

    def _drop_queue(self) -> None:
        self._queue: deque[_QueuedGoal] = deque()
        self._goal_limits = self.limits  # the speeds the command moves to the goal at

    @property
    def goal_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The clamped goal: cup-centre position (m) and 3x3 rotation, world frame."""
        return self._goal_pos_m.copy(), self._goal_rot.copy()

    @property
    def queued_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the queued jog steps end: the last one, else the goal. The next step starts
        from here."""
        if not self._queue:
            return self.goal_pose
        last = self._queue[-1]
        return last.pos_m.copy(), last.rot.copy()

    @property
    def queued_steps(self) -> int:
        """Jog steps waiting behind the goal."""
        return len(self._queue)

    @property
    def queued_s(self) -> float:
        """How long the command takes to the goal and through the queued steps, each at its
        own speed: how far the arm runs behind the keys."""
        total_s = _travel_s(
            self._command_pos_m,
            self._command_rot,
            self._goal_pos_m,
            self._goal_rot,
            self._goal_limits,
        )
        pos_m, rot = self._goal_pos_m, self._goal_rot
        for queued in self._queue:
            total_s += _travel_s(pos_m, rot, queued.pos_m, queued.rot, queued.limits)
            pos_m, rot = queued.pos_m, queued.rot
        return total_s

    @property
    def command_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The pose the IK aims at this tick, on its way to the goal."""
        return self._command_pos_m.copy(), self._command_rot.copy()

    @property
    def joint_goal_active(self) -> bool:
        """Whether a joint goal (the sliders) drives the arm instead of a pose goal."""
        return self._joint_goal_rad is not None

    @property
    def hold_reason(self) -> str | None:
        """Why the arm holds short of the last goal (another IK branch), or None."""
        return self._hold_reason

    def set_goal_pose(self, pos_m: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """Aim at a cup-centre pose, dropping any queued jog steps; returns the goal position
        after clamping."""
        self._drop_queue()
        return self._aim(pos_m, rot)

    def queue_goal_pose(
        self, pos_m: np.ndarray, rot: np.ndarray, speed_m_s: float, angular_speed_rad_s: float
    ) -> None:
        """Add a jog step's pose after the queued ones, to be reached at the given speeds
        (no faster than the workspace's). It is the goal at once when the command is there."""
        limits = replace(
            self.limits,
            max_speed_m_s=min(speed_m_s, self.limits.max_speed_m_s),
            max_angular_speed_rad_s=min(angular_speed_rad_s, self.limits.max_angular_speed_rad_s),
        )
        queued = _QueuedGoal(np.asarray(pos_m, dtype=float), np.asarray(rot, dtype=float), limits)
        if self._queue or not self._at_goal():
            self._queue.append(queued)
            return
        self._aim(queued.pos_m, queued.rot)
        self._goal_limits = limits

    def _at_goal(self) -> bool:
        return (
            self._joint_goal_rad is None
            and float(np.linalg.norm(self._goal_pos_m - self._command_pos_m)) <= _REACHED_M
            and turn_rad(self._command_rot, self._goal_rot) <= _REACHED_RAD
        )

    def _aim(self, pos_m: np.ndarray, rot: np.ndarray) -> np.ndarray:
        goal_rot = clamp_rotation(rot, self.limits)
        goal_pos_m = clamp_position(pos_m, self.limits)
        if self.bowl is not None:
            pitch_rad = cup_angles(goal_rot).pitch_rad
            goal_pos_m = self.bowl.clamp(goal_pos_m, self._command_pos_m, pitch_rad)
        self._goal_pos_m, self._goal_rot = goal_pos_m, goal_rot
        self._joint_goal_rad = None
        return self._goal_pos_m.copy()

    def limit_broken(self, pos_m: np.ndarray, rot: np.ndarray) -> str | None:
        """The limit a goal pose breaks (moving there from `queued_pose`), in words, or None
        when the controller would take it as it is."""
        from_pos_m, from_rot = self.queued_pose
        angles = cup_angles(rot)
        broken = position_violation(pos_m, self.limits) or angles_violation(
            angles, cup_angles(from_rot), self.limits
        )
        if broken is None and self.bowl is not None:
            broken = self.bowl.violation(pos_m, from_pos_m, angles.pitch_rad)
        return broken

    def set_joint_goal(self, q_rad: np.ndarray) -> None:
        """Aim at a joint vector (JOINT_NAMES order); clipped to the arm's joint range."""
        model = self.ik.model
        low, high = model.jnt_range[: model.nq, 0], model.jnt_range[: model.nq, 1]
        self._joint_goal_rad = np.clip(np.asarray(q_rad, dtype=float), low, high)
        self._hold_reason = None
        self._drop_queue()

    def tick(self) -> np.ndarray:
        """Step the station one control tick towards the goal; returns the joint targets."""
        dt_s = 1.0 / self.station.control_hz
        q_previous = self.station.joint_targets_rad
        if self._joint_goal_rad is None:
            q_target = self._pose_step(q_previous, dt_s)
        else:
            max_step_rad = self.ik.config.max_joint_speed_rad_s * dt_s
            q_target = q_previous + np.clip(
                self._joint_goal_rad - q_previous, -max_step_rad, max_step_rad
            )
            self._command_pos_m, self._command_rot = self.ik.site_pose(q_target)
            self._goal_pos_m, self._goal_rot = self._command_pos_m, self._command_rot
        self.station.step(q_target)
        return q_target

    def _pose_step(self, q_previous: np.ndarray, dt_s: float) -> np.ndarray:
        """The joint targets one step of the command towards the goal, or `q_previous` when
        that step would leave the arm's IK branch (the arm then holds)."""
        next_pos_m, next_rot = step_towards(
            self._command_pos_m,
            self._command_rot,
            self._goal_pos_m,
            self._goal_rot,
            dt_s,
            self._goal_limits,
        )
        if self.bowl is not None:
            pitch_rad = cup_angles(next_rot).pitch_rad
            next_pos_m = self.bowl.clamp(next_pos_m, self._command_pos_m, pitch_rad)
        q_target = self.ik.solve(q_previous, next_pos_m, next_rot, dt_s)
        reason = self.ik.branch_change(q_previous, q_target)
        if reason is not None:  # hold where the arm is, which it reaches on its branch
            self._hold_reason = reason
            self._command_pos_m, self._command_rot = self.ik.site_pose(q_previous)
            self._goal_pos_m, self._goal_rot = self._command_pos_m.copy(), self._command_rot.copy()
            self._drop_queue()
            return q_previous
        moved_m = float(np.linalg.norm(next_pos_m - self._command_pos_m))
        turned_rad = float(np.linalg.norm(next_rot - self._command_rot))
        if moved_m > _MOVED_M or turned_rad > _MOVED_RAD:
            self._hold_reason = None
        self._command_pos_m, self._command_rot = next_pos_m, next_rot
        if self._queue and self._at_goal():
            queued = self._queue.popleft()
            self._aim(queued.pos_m, queued.rot)
            self._goal_limits = queued.limits
        return q_target
