"""Offscreen rendering of the scene camera on the CPU (EGL or OSMesa, see `render_backend`)."""

from __future__ import annotations

import os

import mujoco
import numpy as np

from collector.sim.scene import Scene

_FAST_FLAGS_OFF = (
    mujoco.mjtRndFlag.mjRND_SHADOW,
    mujoco.mjtRndFlag.mjRND_REFLECTION,
    mujoco.mjtRndFlag.mjRND_SKYBOX,
)


def _check_gl_backend() -> None:
    """Fail clearly where MuJoCo would try a window system that is not there."""
    from mujoco.rendering.classic import gl_context

    backend = getattr(gl_context.GLContext, "__module__", "")
    if backend.startswith("mujoco.glfw") and not os.environ.get("DISPLAY"):
        raise RuntimeError(
            "MuJoCo picked GLFW and there is no display: set MUJOCO_GL=egl (or osmesa), "
            "or import collector before mujoco so it picks one"
        )


def pose_at(model: mujoco.MjModel, data: mujoco.MjData, qpos: np.ndarray) -> None:
    """Set `data` to the configuration `qpos` with everything a render needs computed.

    A stepped `MjData` holds positions of the step before its `qpos`; a snapshot posed
    this way shows exactly the state `qpos` describes.
    """
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)  # lights that track a body need its COM
    mujoco.mj_camlight(model, data)


class SceneCamera:
    """Renders the scene camera as RGB or as a per-pixel geom-id segmentation."""

    def __init__(self, scene: Scene) -> None:
        _check_gl_backend()
        self.scene = scene
        camera = scene.config.camera
        self._renderer = mujoco.Renderer(scene.model, camera.height_px, camera.width_px)
        for flag in _FAST_FLAGS_OFF:
            self._renderer.scene.flags[flag] = False

    def render_rgb(self, data: mujoco.MjData) -> np.ndarray:
        """(H, W, 3) uint8 image of the scene camera."""
        self._renderer.disable_segmentation_rendering()
        self._renderer.update_scene(data, camera=self.scene.camera_id)
        return self._renderer.render()

    def render_geom_ids(self, data: mujoco.MjData) -> np.ndarray:
        """(H, W) int array: the id of the geom seen at each pixel, -1 for background."""
        self._renderer.enable_segmentation_rendering()
        self._renderer.update_scene(data, camera=self.scene.camera_id)
        segmentation = self._renderer.render()
        self._renderer.disable_segmentation_rendering()
        ids = segmentation[:, :, 0].astype(int)
        ids[segmentation[:, :, 1] != int(mujoco.mjtObj.mjOBJ_GEOM)] = -1
        return ids

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> SceneCamera:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
