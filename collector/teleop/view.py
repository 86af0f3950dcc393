"""`SceneView`: the MuJoCo scene drawn in a viser page, kept in step with the physics.

One frame node per body holds that body's geom meshes (`scene_meshes`); each update moves
only the bodies not welded to the world, and the food pieces, drawn as one batched mesh.
Collision-only geoms are hidden; transparent materials (the glass bowl) keep their alpha.
"""

from __future__ import annotations

import mujoco
import numpy as np
import viser

from collector.sim.scene import Scene
from collector.sim.scene_meshes import food_instances, moving_body_ids, visible_geom_meshes


class SceneView:
    """The scene's nodes under `root` in a viser scene; `update` them from `MjData`."""

    def __init__(self, server: viser.ViserServer, scene: Scene, data: mujoco.MjData) -> None:
        self._server = server
        self.root = "/mujoco"
        model = scene.model
        meshes = visible_geom_meshes(model)
        self._body_frames: dict[int, viser.FrameHandle] = {}
        for body_id in sorted({mesh.body_id for mesh in meshes}):
            self._body_frames[body_id] = server.scene.add_frame(
                f"{self.root}/body_{body_id}",
                show_axes=False,
                position=data.xpos[body_id],
                wxyz=data.xquat[body_id],
            )
        for mesh in meshes:
            server.scene.add_mesh_simple(
                f"{self.root}/body_{mesh.body_id}/geom_{mesh.geom_id}",
                mesh.vertices_m,
                mesh.faces,
                color=mesh.rgb,
                opacity=None if mesh.opacity >= 1.0 else mesh.opacity,
                side="front" if mesh.opacity >= 1.0 else "double",
                cast_shadow=False,
                receive_shadow=False,
            )
        self._moving = [
            body_id for body_id in moving_body_ids(model) if body_id in self._body_frames
        ]
        self._food = food_instances(model)
        self._food_handle: viser.BatchedMeshHandle | None = None
        if self._food is not None:
            count = len(self._food.body_ids)
            self._food_handle = server.scene.add_batched_meshes_simple(
                f"{self.root}/food",
                self._food.vertices_m,
                self._food.faces,
                batched_wxyzs=np.tile(np.array([1.0, 0.0, 0.0, 0.0], dtype=np.float32), (count, 1)),
                batched_positions=data.xpos[self._food.body_ids].astype(np.float32),
                batched_scales=self._food.radii_m,
                batched_colors=_srgb_to_linear_255(self._food.rgb),
                opacity=None if self._food.opacity >= 1.0 else self._food.opacity,
                lod="off",
                cast_shadow=False,
                receive_shadow=False,
            )

    def update(self, data: mujoco.MjData) -> None:
        """Send the poses of the moving bodies and the food pieces in one batch."""
        with self._server.atomic():
            for body_id in self._moving:
                frame = self._body_frames[body_id]
                frame.position = data.xpos[body_id]
                frame.wxyz = data.xquat[body_id]
            if self._food_handle is not None and self._food is not None:
                self._food_handle.batched_positions = data.xpos[self._food.body_ids].astype(
                    np.float32
                )

    def remove(self) -> None:
        """Take every node of this scene off the page (before drawing a rebuilt scene)."""
        for frame in self._body_frames.values():
            frame.remove()
        if self._food_handle is not None:
            self._food_handle.remove()


def _srgb_to_linear_255(rgb: tuple[int, int, int]) -> np.ndarray:
    """viser's batched meshes take instance colours as linear RGB (three.js `setColorAt`),
    its plain meshes as sRGB: convert so the food looks as MuJoCo draws it."""
    srgb = np.asarray(rgb, dtype=float) / 255.0
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    return np.round(linear * 255.0).astype(np.uint8)
