"""The bowl: a drawn surface of revolution and an invisible collision shell of boxes.

Bowl frame: origin at the centre of the bowl's outer bottom on the table top, +z up. The
inner floor is at `floor_thickness_m`, the rim at `floor_thickness_m + depth_m`.

A fixed bowl is part of the world. A free bowl has a free joint, the mass and inertia of its
drawn wall (MuJoCo integrates the closed mesh at the material's density) and a ring of
small feet, its only geoms that touch the table, at the material's friction on a table: the
shell and the floor never collide with the environment, so the bowl rests on the feet alone,
whose sphere-box contacts (one each, eight in all) hold it still where a single convex
contact under a flat floor would let it rock.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from collector.sim import collision
from collector.sim.conditions import BowlSpec
from collector.sim.geometry import quat_from_axes

BOWL_BODY = "bowl"
BOWL_VISUAL_GEOM = "bowl_visual"
_WALL_SEGMENTS = 24
_LATHE_SEGMENTS = 48
_COLLISION_GROUP = 3  # hidden in renders, as Menagerie hides its collision geoms
_FOOT_COUNT = 8


@dataclass(frozen=True)
class BowlMaterial:
    """What a bowl is made of, as far as the physics of a free bowl needs it."""

    name: str
    density_kg_m3: float
    table_friction: float  # sliding friction coefficient of the bowl's foot on the table


GLASS = BowlMaterial("glass", density_kg_m3=2500.0, table_friction=0.5)
POLYPROPYLENE = BowlMaterial("polypropylene", density_kg_m3=900.0, table_friction=0.35)


def material_of(bowl: BowlSpec) -> BowlMaterial:
    """Glass for a transparent bowl, polypropylene for an opaque one: the paper's bowls are
    one glass bowl and three plastic ones, so transparency names the material."""
    return GLASS if bowl.transparent else POLYPROPYLENE


def floor_thickness_m(bowl: BowlSpec) -> float:
    return 2.0 * bowl.wall_thickness_m


def rim_height_m(bowl: BowlSpec) -> float:
    """Height of the rim above the table top."""
    return floor_thickness_m(bowl) + bowl.depth_m


def inner_radius_m(bowl: BowlSpec, height_m: np.ndarray | float) -> np.ndarray | float:
    """Inner radius of the wall at `height_m` above the table (clamped to floor..rim)."""
    fraction = np.clip((np.asarray(height_m) - floor_thickness_m(bowl)) / bowl.depth_m, 0.0, 1.0)
    return bowl.floor_radius_m + fraction * (bowl.top_radius_m - bowl.floor_radius_m)


def outer_profile_m(bowl: BowlSpec) -> np.ndarray:
    """(radius, height) points of the outer silhouette: bottom edge and rim, for projection."""
    outer = bowl.wall_thickness_m * 1.5
    return np.array(
        [[bowl.floor_radius_m + outer * 0.5, 0.0], [bowl.top_radius_m + outer, rim_height_m(bowl)]]
    )


def add_bowl(
    spec: mujoco.MjSpec,
    bowl: BowlSpec,
    center_xy_m: tuple[float, float],
    material: str,
    fixed: bool,
) -> mujoco.MjsBody:
    """Add the bowl at `center_xy_m` on the table top (z = 0) and return its body; with
    `fixed` False it is a free body standing on its feet."""
    body = spec.worldbody.add_body(name=BOWL_BODY, pos=[center_xy_m[0], center_xy_m[1], 0.0])
    mesh_name = f"bowl_{bowl.name}_mesh"
    vertices, faces = _lathe_mesh(bowl)
    spec.add_mesh(
        name=mesh_name,
        uservert=vertices.ravel().tolist(),
        userface=faces.ravel().tolist(),
        inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_EXACT,
    )
    visual = body.add_geom(
        name=BOWL_VISUAL_GEOM,
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname=mesh_name,
        material=material,
        group=1,
        density=material_of(bowl).density_kg_m3,  # the body's mass and inertia: the wall's
    )
    collision.make_visual_only(visual)
    for geom in _add_collision_shell(body, bowl):
        collision.assign(geom, collision.ENVIRONMENT)
        geom.group = _COLLISION_GROUP
        geom.friction = [0.6, 0.005, 0.0001]
        geom.density = 0.0
    if not fixed:
        body.add_freejoint()
        _add_feet(body, bowl)
    return body


def _add_feet(body: mujoco.MjsBody, bowl: BowlSpec) -> None:
    """Spheres under the floor's edge that touch the table (and distractors) and nothing else:
    they collide with the environment, which the environment's own masks leave out."""
    radius = bowl.wall_thickness_m / 2
    friction = material_of(bowl).table_friction
    for index in range(_FOOT_COUNT):
        azimuth = 2 * np.pi * index / _FOOT_COUNT
        geom = body.add_geom(
            name=f"bowl_foot_{index}",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[radius, 0, 0],
            pos=[
                bowl.floor_radius_m * np.cos(azimuth),
                bowl.floor_radius_m * np.sin(azimuth),
                radius,
            ],
            friction=[friction, 0.005, 0.0001],
            priority=1,  # the foot's friction, not the table's, decides the contact
            density=0.0,
            group=_COLLISION_GROUP,
        )
        geom.contype = 0
        geom.conaffinity = collision.ENVIRONMENT


def _add_collision_shell(body: mujoco.MjsBody, bowl: BowlSpec) -> list[mujoco.MjsGeom]:
    thickness = bowl.wall_thickness_m
    floor_top = floor_thickness_m(bowl)
    geoms = [
        body.add_geom(
            name="bowl_floor",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[bowl.floor_radius_m + thickness, floor_top / 2, 0],
            pos=[0, 0, floor_top / 2],
        )
    ]
    flare_rad = np.arctan2(bowl.top_radius_m - bowl.floor_radius_m, bowl.depth_m)
    slant_length = bowl.depth_m / np.cos(flare_rad) + 2 * floor_top
    panel_width = 2 * (bowl.top_radius_m + thickness) * np.tan(np.pi / _WALL_SEGMENTS) * 1.05
    mid_radius = (bowl.floor_radius_m + bowl.top_radius_m) / 2
    for index in range(_WALL_SEGMENTS):
        azimuth = 2 * np.pi * index / _WALL_SEGMENTS
        radial = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
        tangent = np.array([-np.sin(azimuth), np.cos(azimuth), 0.0])
        up_slant = np.sin(flare_rad) * radial + np.array([0, 0, np.cos(flare_rad)])
        outward = np.cross(tangent, up_slant)
        inner_middle = mid_radius * radial + np.array([0, 0, floor_top + bowl.depth_m / 2])
        geoms.append(
            body.add_geom(
                name=f"bowl_wall_{index}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[panel_width / 2, slant_length / 2, thickness / 2],
                pos=inner_middle + outward * thickness / 2,
                quat=quat_from_axes(tangent, up_slant),
            )
        )
    return geoms


def _lathe_profile_m(bowl: BowlSpec) -> np.ndarray:
    """Closed (radius, height) profile: outer bottom centre → outer wall → rim → inner floor."""
    thickness = bowl.wall_thickness_m
    floor_top = floor_thickness_m(bowl)
    rim = rim_height_m(bowl)
    outer_bottom = bowl.floor_radius_m + thickness * 0.5
    outer_top = bowl.top_radius_m + thickness
    rim_round = [
        (
            bowl.top_radius_m + thickness / 2 + thickness / 2 * np.cos(angle),
            rim + thickness / 2 * np.sin(angle),
        )
        for angle in np.linspace(0.0, np.pi, 5)
    ]
    return np.array(
        [
            (0.0, 0.0),
            (outer_bottom - thickness, 0.0),
            (outer_bottom, thickness),
            (outer_top, rim),
            *rim_round,
            (bowl.top_radius_m, rim),
            (bowl.floor_radius_m, floor_top + thickness),
            (bowl.floor_radius_m - thickness, floor_top),
            (0.0, floor_top),
        ]
    )


def _lathe_mesh(bowl: BowlSpec) -> tuple[np.ndarray, np.ndarray]:
    """Revolve the profile into a closed triangle mesh (one vertex at each pole)."""
    profile = _lathe_profile_m(bowl)
    ring = profile[1:-1]
    azimuths = np.linspace(0.0, 2 * np.pi, _LATHE_SEGMENTS, endpoint=False)
    rings = np.stack(
        [
            np.column_stack([ring[:, 0] * np.cos(a), ring[:, 0] * np.sin(a), ring[:, 1]])
            for a in azimuths
        ]
    )
    ring_size = len(ring)
    vertices = np.vstack([rings.reshape(-1, 3), [[0, 0, profile[0, 1]], [0, 0, profile[-1, 1]]]])
    bottom_pole, top_pole = len(vertices) - 2, len(vertices) - 1
    faces = []
    for segment in range(_LATHE_SEGMENTS):
        this_ring = segment * ring_size
        next_ring = ((segment + 1) % _LATHE_SEGMENTS) * ring_size
        faces.append((bottom_pole, next_ring, this_ring))
        faces.append((top_pole, this_ring + ring_size - 1, next_ring + ring_size - 1))
        for point in range(ring_size - 1):
            a, b = this_ring + point, this_ring + point + 1
            c, d = next_ring + point, next_ring + point + 1
            faces.append((a, c, b))
            faces.append((b, c, d))
    return vertices, np.array(faces, dtype=int)
