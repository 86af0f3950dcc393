"""Small rotation helpers shared by the scene builders (MuJoCo quaternions are w, x, y, z)."""

from __future__ import annotations

import mujoco
import numpy as np


def quat_from_axes(x_axis: np.ndarray, y_axis: np.ndarray) -> np.ndarray:
    """Quaternion of the frame whose x and y axes are given (z = x × y), parent coordinates."""
    x_unit = np.asarray(x_axis, dtype=float)
    x_unit = x_unit / np.linalg.norm(x_unit)
    y_unit = np.asarray(y_axis, dtype=float)
    y_unit = y_unit - x_unit * float(x_unit @ y_unit)
    y_unit = y_unit / np.linalg.norm(y_unit)
    rotation = np.column_stack([x_unit, y_unit, np.cross(x_unit, y_unit)])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation.ravel())
    return quat


def rotation_x(angle_rad: float) -> np.ndarray:
    """3x3 rotation about the x axis."""
    cos, sin = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, cos, -sin], [0.0, sin, cos]])
