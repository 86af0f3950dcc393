"""`SceneView`: the MuJoCo scene drawn in a viser page, kept in step with the physics.

One frame node per body holds that body's geom meshes (`scene_meshes`); each update moves
the bodies not welded to the world, and the food pieces, drawn as one batched mesh, that
moved visibly since they were last sent. Collision-only geoms are hidden; transparent
materials (the glass bowl) keep their alpha.

The page redraws its whole scene after every pose update, and viser applies the server's
messages, the status too, once per drawn frame: a slow frame delays every message. A
browser without a GPU draws WebGL in software, where a frame's time grows with the
triangles and the lighting. So nothing is sent while the scene holds still, and
`ViewDetail` sets how finely the page draws: by default the arm's meshes simplified
towards 1,000 faces each (38k faces for the arm and spoon instead of 121k), the food as
80-face spheres and no environment map; `FULL_DETAIL` draws what MuJoCo loads.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import viser

from collector.sim.scene import Scene
from collector.sim.scene_meshes import food_instances, moving_body_ids, visible_geom_meshes


@dataclass(frozen=True)
class ViewDetail:
    """How finely the page draws the scene."""

    max_faces_per_mesh: int | None = 1000  # finer meshes simplified towards it; None: as loaded
    food_sphere_subdivisions: int = 1  # icosphere of 20 * 4**n faces per food piece
    environment_map: bool = False  # viser's image-based lighting on top of its default
    # lights (set by the server, once); it costs a software renderer a third of its frames

    def __post_init__(self) -> None:
        if self.max_faces_per_mesh is not None and self.max_faces_per_mesh < 4:
            raise ValueError(f"max_faces_per_mesh must be >= 4, got {self.max_faces_per_mesh}")
        if not 0 <= self.food_sphere_subdivisions <= 4:
            raise ValueError(
                f"food_sphere_subdivisions must be in [0, 4], got {self.food_sphere_subdivisions}"
            )


MOVED_M = 2e-4  # a body that moved less since it was last sent is not sent
TURNED_RAD = 2e-3  # nor one that turned less
FOOD_MOVED_M = 1e-3  # nor the food while no piece moved more (about a pixel of the page's
# first view): a few pieces creep for seconds after they settle

FULL_DETAIL = ViewDetail(max_faces_per_mesh=None, food_sphere_subdivisions=2, environment_map=True)


class SceneView:
    """The scene's nodes under `root` in a viser scene; `update` them from `MjData`."""

    def __init__(
        self,
        server: viser.ViserServer,
        scene: Scene,
        data: mujoco.MjData,
        detail: ViewDetail = ViewDetail(),
    ) -> None:
        self._server = server
        self.root = "/mujoco"
        model = scene.model
        meshes = visible_geom_meshes(model, detail.max_faces_per_mesh)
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
        self._sent_positions_m = data.xpos[self._moving].copy()
        self._sent_quats = data.xquat[self._moving].copy()
        self._food = food_instances(model, detail.food_sphere_subdivisions)
        self._food_handle: viser.BatchedMeshHandle | None = None
        self._sent_food_m = np.zeros((0, 3))
        if self._food is not None:
            count = len(self._food.body_ids)
            self._sent_food_m = data.xpos[self._food.body_ids].copy()
            self._food_handle = server.scene.add_batched_meshes_simple(
                f"{self.root}/food",
                self._food.vertices_m,
                self._food.faces,
                batched_wxyzs=np.tile(np.array([1.0, 0.0, 0.0, 0.0], dtype=np.float32), (count, 1)),
                batched_positions=self._sent_food_m.astype(np.float32),
                batched_scales=self._food.radii_m,
                batched_colors=_srgb_to_linear_255(self._food.rgb),
                opacity=None if self._food.opacity >= 1.0 else self._food.opacity,
                lod="off",
                cast_shadow=False,
                receive_shadow=False,
            )

    def update(self, data: mujoco.MjData) -> int:
        """Send, in one batch, the poses of the bodies that moved or turned visibly since
        they were last sent, and the food's positions if a piece did (a page whose scene
        holds still draws no frame, so it answers at once); return how many nodes it
        moved (the food counts as one)."""
        positions_m = data.xpos[self._moving]
        quats = data.xquat[self._moving]
        moved = np.linalg.norm(positions_m - self._sent_positions_m, axis=1) > MOVED_M
        cos_half_turn = np.abs(np.sum(quats * self._sent_quats, axis=1)).clip(max=1.0)
        changed = moved | (2.0 * np.arccos(cos_half_turn) > TURNED_RAD)
        food_positions_m = None
        if self._food is not None:
            food_positions_m = data.xpos[self._food.body_ids]
            shift_m = np.linalg.norm(food_positions_m - self._sent_food_m, axis=1)
            if shift_m.max(initial=0.0) <= FOOD_MOVED_M:
                food_positions_m = None
        if not changed.any() and food_positions_m is None:
            return 0
        with self._server.atomic():
            for index in np.flatnonzero(changed):
                frame = self._body_frames[self._moving[index]]
                frame.position = positions_m[index]
                frame.wxyz = quats[index]
            self._sent_positions_m[changed] = positions_m[changed]
            self._sent_quats[changed] = quats[changed]
            if self._food_handle is not None and food_positions_m is not None:
                self._food_handle.batched_positions = food_positions_m.astype(np.float32)
                self._sent_food_m = food_positions_m.copy()
        return int(changed.sum()) + (food_positions_m is not None)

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
