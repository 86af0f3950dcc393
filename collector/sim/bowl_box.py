"""The bowl's exact bounding box in the camera image, from its geometry.

The bowl's outer surface is a frustum between its bottom circle and its rim circle; the
image of a frustum lies inside the convex hull of the images of those two circles, and the
hull touches the silhouette, so the box of the projected circles is the bowl's box, at
whatever pose the bowl stands in.
"""

from __future__ import annotations

import numpy as np

from collector.recording.types import BoxPx
from collector.sim.bowl import outer_profile_m
from collector.sim.camera import project_points
from collector.sim.scene import Scene

_CIRCLE_POINTS = 360


def bowl_box_px(scene: Scene, T_world_bowl: np.ndarray | None = None) -> BoxPx:
    """The bowl's box in the scene camera's image, clipped to the image, with the bowl frame
    at `T_world_bowl` (4x4; None: where the scene places it)."""
    T = scene.T_world_bowl() if T_world_bowl is None else T_world_bowl
    angles = np.linspace(0.0, 2 * np.pi, _CIRCLE_POINTS, endpoint=False)
    circle = np.column_stack([np.cos(angles), np.sin(angles)])
    rings_in_bowl = np.vstack(
        [
            np.column_stack([radius * circle, np.full(len(circle), height)])
            for radius, height in outer_profile_m(scene.bowl)
        ]
    )
    rings = rings_in_bowl @ T[:3, :3].T + T[:3, 3]
    pixels, _depth = project_points(rings, scene.T_world_cam, scene.intrinsics)
    box = BoxPx(*pixels.min(axis=0), *pixels.max(axis=0))
    return box.clipped(scene.intrinsics.width_px, scene.intrinsics.height_px)
