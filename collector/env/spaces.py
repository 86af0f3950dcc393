"""The Scoop environment's spaces, and its observation made from what a station shows.

Observation: a `Dict` of the camera image at the recorded camera's size and the six
measured joint positions. Action: the six joint targets for the end of the next camera
frame, absolute, in rad, bounded by the arm model's joint limits (JOINT_NAMES order for
both). Both are float64, MuJoCo's own precision.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gymnasium import spaces

from collector.recording.contract import JOINT_COUNT, JOINT_NAMES
from collector.sim.scene import build_arm_model
from collector.sim.scene_config import CameraConfig

IMAGE_KEY = "image"  # (H, W, 3) uint8, the scene camera's RGB
JOINTS_KEY = "joint_positions_rad"  # (6,) float64, measured, JOINT_NAMES order


def joint_limits_rad(robot_mjcf: Path | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(low, high), each (6,), the arm model's joint ranges in JOINT_NAMES order."""
    model = build_arm_model(robot_mjcf)
    ranges = np.array([model.joint(name).range for name in JOINT_NAMES], dtype=np.float64)
    return ranges[:, 0].copy(), ranges[:, 1].copy()


def action_space(limits_rad: tuple[np.ndarray, np.ndarray]) -> spaces.Box:
    """Absolute joint targets within the joint limits."""
    low, high = limits_rad
    return spaces.Box(low, high, (JOINT_COUNT,), np.float64)


def observation_space(
    camera: CameraConfig, limits_rad: tuple[np.ndarray, np.ndarray]
) -> spaces.Dict:
    """The camera image and the measured joint positions."""
    low, high = limits_rad
    image = spaces.Box(0, 255, (camera.height_px, camera.width_px, 3), np.uint8)
    joints = spaces.Box(low, high, (JOINT_COUNT,), np.float64)
    return spaces.Dict({IMAGE_KEY: image, JOINTS_KEY: joints})


def scoop_observation(rgb: np.ndarray, joint_positions_rad: np.ndarray) -> dict[str, np.ndarray]:
    """The environment's observation of one frame, in arrays of its own (callers keep it)."""
    return {
        IMAGE_KEY: np.array(rgb, dtype=np.uint8),
        JOINTS_KEY: np.array(joint_positions_rad, dtype=np.float64),
    }
