"""The bowl's exact bounding box in the camera image, from its geometry.

The bowl's outer surface is a frustum between its bottom circle and its rim circle; the
image of a frustum lies inside the convex hull of the images of those two circles, and the
hull touches the silhouette, so the box of the projected circles is the bowl's box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from collector.sim.bowl import outer_profile_m
from collector.sim.camera import project_points
from collector.sim.scene import Scene

_CIRCLE_POINTS = 360


@dataclass(frozen=True)
class BoxPx:
    """Axis-aligned box in pixels, (0, 0) at the image's top-left corner, max exclusive."""

    x_min: float
    y_min: float
    x_max: float
    y_max: float

    @property
    def centre_px(self) -> tuple[float, float]:
        """(u, v) of the box's centre in pixels."""
        return (self.x_min + self.x_max) / 2, (self.y_min + self.y_max) / 2

    @property
    def area_px(self) -> float:
        return max(0.0, self.x_max - self.x_min) * max(0.0, self.y_max - self.y_min)

    def iou(self, other: BoxPx) -> float:
        inner = BoxPx(
            max(self.x_min, other.x_min),
            max(self.y_min, other.y_min),
            min(self.x_max, other.x_max),
            min(self.y_max, other.y_max),
        )
        union = self.area_px + other.area_px - inner.area_px
        return inner.area_px / union if union > 0 else 0.0

    def clipped(self, width_px: int, height_px: int) -> BoxPx:
        return BoxPx(
            float(np.clip(self.x_min, 0, width_px)),
            float(np.clip(self.y_min, 0, height_px)),
            float(np.clip(self.x_max, 0, width_px)),
            float(np.clip(self.y_max, 0, height_px)),
        )


def bowl_box_px(scene: Scene) -> BoxPx:
    """The bowl's box in the scene camera's image, clipped to the image."""
    angles = np.linspace(0.0, 2 * np.pi, _CIRCLE_POINTS, endpoint=False)
    circle = np.column_stack([np.cos(angles), np.sin(angles)])
    rings = [
        np.column_stack([scene.bowl_xy_m + radius * circle, np.full(len(circle), height)])
        for radius, height in outer_profile_m(scene.bowl)
    ]
    pixels, _depth = project_points(np.vstack(rings), scene.T_world_cam, scene.intrinsics)
    box = BoxPx(*pixels.min(axis=0), *pixels.max(axis=0))
    return box.clipped(scene.intrinsics.width_px, scene.intrinsics.height_px)


def box_of_mask(mask: np.ndarray) -> BoxPx | None:
    """Box of the true pixels of a (H, W) mask (pixel edges), or None when it is empty."""
    rows = np.flatnonzero(mask.any(axis=1))
    columns = np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0:
        return None
    return BoxPx(float(columns[0]), float(rows[0]), float(columns[-1] + 1), float(rows[-1] + 1))
