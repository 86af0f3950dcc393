"""The static RGB camera: placement, pinhole intrinsics and projection of world points.

MuJoCo's camera frame looks along its -z with +y up. The optical frame used for intrinsics
and recordings is the computer-vision one: +x right, +y down, +z forward. Pixels are
continuous coordinates with (0, 0) at the top-left corner of the top-left pixel.
"""

from __future__ import annotations

import numpy as np

from collector.recording.types import CameraIntrinsics
from collector.sim.scene_config import CameraConfig

CAMERA_NAME = "scene_camera"
_WORLD_UP = np.array([0.0, 0.0, 1.0])
_MUJOCO_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0])


def intrinsics_from_config(camera: CameraConfig) -> CameraIntrinsics:
    """The ideal pinhole of a rendered camera: square pixels, principal point at the centre."""
    focal_px = camera.height_px / 2 / np.tan(np.deg2rad(camera.fovy_deg) / 2)
    return CameraIntrinsics(
        camera.width_px,
        camera.height_px,
        focal_px,
        focal_px,
        camera.width_px / 2,
        camera.height_px / 2,
    )


def rotation_world_mujoco_camera(camera: CameraConfig) -> np.ndarray:
    """3x3 rotation of MuJoCo's camera frame (x right, y up, -z forward) in the world."""
    forward = np.asarray(camera.target_m, float) - np.asarray(camera.pos_m, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, _WORLD_UP)
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return np.column_stack([right, up, -forward])


def T_world_optical(camera: CameraConfig) -> np.ndarray:
    """4x4 pose of the optical frame (x right, y down, z forward) in the world."""
    transform = np.eye(4)
    transform[:3, :3] = rotation_world_mujoco_camera(camera) @ _MUJOCO_FROM_OPTICAL
    transform[:3, 3] = camera.pos_m
    return transform


def project_points(
    points_world_m: np.ndarray,
    T_world_cam: np.ndarray,
    intrinsics: CameraIntrinsics,
) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (N, 2) of world points and their depth along the optical axis (N,)."""
    points = np.atleast_2d(points_world_m)
    rotation, origin = T_world_cam[:3, :3], T_world_cam[:3, 3]
    points_cam = (points - origin) @ rotation
    depth = points_cam[:, 2]
    u = intrinsics.cx_px + intrinsics.fx_px * points_cam[:, 0] / depth
    v = intrinsics.cy_px + intrinsics.fy_px * points_cam[:, 1] / depth
    return np.column_stack([u, v]), depth
