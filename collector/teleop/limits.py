"""Where the teleoperated spoon may go, and how fast its commanded pose may move.

The operator's gizmo can be dragged anywhere, through the table or out of the arm's reach;
the commanded cup pose never is. `clamp_position` pulls a goal into the workspace, and
`step_towards` moves the command towards the goal at bounded linear and angular speed, so
the arm follows smoothly and never jumps. Positions are of the cup-centre site, world frame
(origin at the robot base on the table top, +z up); rotations are 3x3, cup axes in the world.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class WorkspaceLimits:
    """The box-and-shell the cup centre stays in, and the command's speed limits."""

    min_height_m: float = 0.006  # above the table top: the cup floor can still touch a bowl's
    max_height_m: float = 0.70
    shoulder_m: tuple[float, float, float] = (0.0, 0.0, 0.163)  # UR5e shoulder joint
    max_reach_m: float = 0.80  # cup centre from the shoulder; the arm is stretched at ~0.95
    min_radius_m: float = 0.18  # cup centre from the base's vertical axis
    max_speed_m_s: float = 0.40
    max_angular_speed_rad_s: float = 1.5


def clamp_position(goal_pos_m: np.ndarray, limits: WorkspaceLimits) -> np.ndarray:
    """The workspace point nearest `goal_pos_m` (up to the order of the limits)."""
    pos = np.asarray(goal_pos_m, dtype=float).copy()
    shoulder = np.asarray(limits.shoulder_m)
    from_shoulder = pos - shoulder
    distance = float(np.linalg.norm(from_shoulder))
    if distance > limits.max_reach_m:
        pos = shoulder + from_shoulder * (limits.max_reach_m / distance)
    radius = float(np.hypot(pos[0], pos[1]))
    if radius < limits.min_radius_m:
        direction = pos[:2] / radius if radius > 1e-9 else np.array([0.0, 1.0])
        pos[:2] = direction * limits.min_radius_m
    pos[2] = float(np.clip(pos[2], limits.min_height_m, limits.max_height_m))
    return pos


def step_towards(
    pos_m: np.ndarray,
    rot: np.ndarray,
    goal_pos_m: np.ndarray,
    goal_rot: np.ndarray,
    dt_s: float,
    limits: WorkspaceLimits,
) -> tuple[np.ndarray, np.ndarray]:
    """The pose one tick of `dt_s` from (`pos_m`, `rot`) towards the goal, moving at most
    `max_speed_m_s` and turning at most `max_angular_speed_rad_s`."""
    offset = np.asarray(goal_pos_m, dtype=float) - pos_m
    distance = float(np.linalg.norm(offset))
    max_step_m = limits.max_speed_m_s * dt_s
    next_pos = pos_m + (offset if distance <= max_step_m else offset * (max_step_m / distance))

    quat, goal_quat = rotation_to_quat(rot), rotation_to_quat(goal_rot)
    rotation_vector = np.zeros(3)  # goal relative to current, in the current frame
    mujoco.mju_subQuat(rotation_vector, goal_quat, quat)
    angle = float(np.linalg.norm(rotation_vector))
    max_turn_rad = limits.max_angular_speed_rad_s * dt_s
    if angle > max_turn_rad:
        rotation_vector *= max_turn_rad / angle
    mujoco.mju_quatIntegrate(quat, rotation_vector, 1.0)
    return next_pos, quat_to_rotation(quat)


def rotation_to_quat(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a 3x3 rotation."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rot, dtype=float).ravel())
    return quat


def quat_to_rotation(quat_wxyz: np.ndarray) -> np.ndarray:
    """3x3 rotation of a quaternion (w, x, y, z), normalised first."""
    quat = np.asarray(quat_wxyz, dtype=float)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat / np.linalg.norm(quat))
    return rot.reshape(3, 3)
