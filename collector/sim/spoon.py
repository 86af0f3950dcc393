"""The spoon: a short handle on the flange and a ladle-like cup bent forward from it.

A straight spoon cannot scoop with a UR5e (the 4 cm flange reaches the bowl rim before the
cup is level in the bowl), so the cup is bent 60° from the handle, as a ladle is. Handle plus
cup measure 10.0 cm along the spoon, the paper's length.

Frames. The spoon frame sits on the flange (Menagerie's `attachment_site`): +z along the
tool axis, away from the flange. The cup frame `spoon_cup` sits at the centre of the cup
floor: +y along the cup from its back to its tip, +z the floor normal into the cup, +x across.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from collector.sim import collision
from collector.sim.geometry import quat_from_axes, rotation_x

SPOON_BODY = "spoon"
CUP_BODY = "spoon_cup"
TIP_SITE = "spoon_tip"
CUP_CENTER_SITE = "spoon_cup_center"


@dataclass(frozen=True)
class SpoonSpec:
    """Spoon dimensions in metres. The 60° bend is what lets the cup lie level in the bowl:
    with a straight spoon or a shallower bend the flange or the wrist meets the rim first."""

    handle_length_m: float = 0.045
    handle_radius_m: float = 0.004
    cup_length_m: float = 0.055
    cup_width_m: float = 0.040
    bend_rad: float = np.deg2rad(60.0)  # angle between the handle and the cup's long axis
    floor_thickness_m: float = 0.003
    wall_thickness_m: float = 0.0025
    wall_height_back_m: float = 0.015
    wall_height_side_m: float = 0.012
    wall_height_tip_m: float = 0.004
    wall_outward_tilt_rad: float = np.deg2rad(25.0)
    floor_strips: int = 5
    wall_segments: int = 16
    friction: float = 0.8
    density_kg_m3: float = 2700.0  # aluminium: ~60 g with the mount, ~35 g the cup

    @property
    def total_length_m(self) -> float:
        return self.handle_length_m + self.cup_length_m


def add_spoon(flange: mujoco.MjsBody, site: mujoco.MjsSite, material: str, spec: SpoonSpec) -> None:
    """Fix the spoon to `flange`, in the frame of the flange `site`."""
    spoon = flange.add_body(name=SPOON_BODY, pos=site.pos, quat=site.quat)
    mount = spoon.add_geom(
        name="spoon_mount",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.02, 0.004, 0],
        pos=[0, 0, 0.004],
        material=material,
        density=spec.density_kg_m3,
    )
    handle = spoon.add_geom(
        name="spoon_handle",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, 0.008, 0, 0, spec.handle_length_m],
        size=[spec.handle_radius_m, 0, 0],
        material=material,
        density=spec.density_kg_m3,
    )
    rotation_spoon_cup = _rotation_spoon_cup(spec.bend_rad)
    cup_axis = rotation_spoon_cup[:, 1]
    cup = spoon.add_body(
        name=CUP_BODY,
        pos=np.array([0, 0, spec.handle_length_m]) + cup_axis * spec.cup_length_m / 2,
        quat=quat_from_axes(rotation_spoon_cup[:, 0], rotation_spoon_cup[:, 1]),
    )
    cup_geoms = [*_add_floor(cup, spec, material), *_add_walls(cup, spec, material)]
    for geom in (mount, handle, *cup_geoms):
        collision.assign(geom, collision.ROBOT)
        geom.friction = [spec.friction, 0.005, 0.0001]
    cup.add_site(name=CUP_CENTER_SITE, pos=[0, 0, 0], size=[0.002, 0, 0])
    cup.add_site(name=TIP_SITE, pos=[0, spec.cup_length_m / 2, 0], size=[0.002, 0, 0])


def _rotation_spoon_cup(bend_rad: float) -> np.ndarray:
    """Columns: the cup's x (across), y (back to tip) and z (into the cup), spoon frame.

    The cup's long axis is the tool axis turned by `bend_rad` towards the spoon's +y; its
    floor normal faces back towards the flange, as a ladle's bowl faces its handle.
    """
    cup_y = rotation_x(-bend_rad) @ np.array([0.0, 0.0, 1.0])
    cup_z = rotation_x(-bend_rad) @ np.array([0.0, 1.0, 0.0])
    return np.column_stack([np.cross(cup_y, cup_z), cup_y, cup_z])


def _add_floor(cup: mujoco.MjsBody, spec: SpoonSpec, material: str) -> list[mujoco.MjsGeom]:
    """An elliptical floor from strips across the cup, its top face at cup z = 0."""
    half_width, half_length = spec.cup_width_m / 2, spec.cup_length_m / 2
    strip_length = spec.cup_length_m / spec.floor_strips
    geoms = []
    for index in range(spec.floor_strips):
        y_center = -half_length + (index + 0.5) * strip_length
        strip_half_width = half_width * np.sqrt(1.0 - (abs(y_center) / half_length) ** 2 * 0.8)
        geoms.append(
            cup.add_geom(
                name=f"spoon_floor_{index}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[strip_half_width, strip_length / 2, spec.floor_thickness_m / 2],
                pos=[0, y_center, -spec.floor_thickness_m / 2],
                material=material,
                density=spec.density_kg_m3,
            )
        )
    return geoms


def _wall_height_m(spec: SpoonSpec, sin_angle: float) -> float:
    """Wall height around the rim: `sin_angle` is -1 at the back, 0 at the sides, 1 at the tip."""
    if sin_angle < 0:
        return spec.wall_height_side_m + (spec.wall_height_back_m - spec.wall_height_side_m) * (
            -sin_angle
        )
    return spec.wall_height_side_m + (spec.wall_height_tip_m - spec.wall_height_side_m) * sin_angle


def _add_walls(cup: mujoco.MjsBody, spec: SpoonSpec, material: str) -> list[mujoco.MjsGeom]:
    """Thin boxes around the floor's ellipse, tilted outward, low at the tip."""
    half_width, half_length = spec.cup_width_m / 2, spec.cup_length_m / 2
    angles = np.linspace(0.0, 2 * np.pi, spec.wall_segments, endpoint=False)
    points = np.column_stack([half_width * np.cos(angles), half_length * np.sin(angles)])
    geoms = []
    for index, angle in enumerate(angles):
        start, end = points[index], points[(index + 1) % len(points)]
        middle_angle = angle + np.pi / spec.wall_segments
        middle = np.array(
            [half_width * np.cos(middle_angle), half_length * np.sin(middle_angle), 0.0]
        )
        tangent = np.append(end - start, 0.0)
        segment_length = float(np.linalg.norm(tangent))
        tangent /= segment_length
        outward = np.cross(tangent, [0.0, 0.0, 1.0])
        tilt = spec.wall_outward_tilt_rad
        up = np.cos(tilt) * np.array([0.0, 0.0, 1.0]) + np.sin(tilt) * outward
        height = _wall_height_m(spec, float(np.sin(middle_angle)))
        center = middle + up * height / 2 + np.cross(tangent, up) * spec.wall_thickness_m / 2
        geoms.append(
            cup.add_geom(
                name=f"spoon_wall_{index}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[segment_length / 2 * 1.08, height / 2, spec.wall_thickness_m / 2],
                pos=center - np.array([0, 0, spec.floor_thickness_m / 2]),
                quat=quat_from_axes(tangent, up),
                material=material,
                density=spec.density_kg_m3,
            )
        )
    return geoms
