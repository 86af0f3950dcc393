"""Triangle meshes of a compiled MuJoCo model's geoms, for drawing the scene elsewhere.

Mesh geoms come from `model.mesh_vert`/`model.mesh_face` (already in the geom frame);
primitives are made with trimesh. Every mesh is expressed in its body's frame, so a viewer
draws one node per body and only moves the bodies. Food pieces are left out: they are drawn
together as one instanced mesh (`food_instances`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

from collector.sim.food import FOOD_PIECE_PREFIX

COLLISION_GROUP = 3  # Menagerie and the scene builders put collision-only geoms here
PLANE_HALF_SIZE_M = 3.0  # an infinite MuJoCo plane is drawn this large
_PLANE_THICKNESS_M = 0.002
_SPHERE_SUBDIVISIONS = 2
SIMPLIFIED_OUTLINE_M = 0.003  # a simplified mesh's bounds stay this close to the original's


@dataclass(frozen=True)
class GeomMesh:
    """One visible geom as triangles in its body's frame."""

    geom_id: int
    body_id: int
    vertices_m: np.ndarray  # (V, 3) float32, body frame
    faces: np.ndarray  # (F, 3) uint32
    rgb: tuple[int, int, int]  # 0-255
    opacity: float  # 0-1, from the geom's (or its material's) alpha


def geom_rgba(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """The RGBA (0-1) a geom is drawn with: its material's when it has one."""
    material = int(model.geom_matid[geom_id])
    return model.mat_rgba[material] if material >= 0 else model.geom_rgba[geom_id]


def is_food_body(model: mujoco.MjModel, body_id: int) -> bool:
    return model.body(body_id).name.startswith(FOOD_PIECE_PREFIX)


def visible_geom_meshes(
    model: mujoco.MjModel, max_faces_per_mesh: int | None = None
) -> list[GeomMesh]:
    """Every geom a person should see: not collision-only, not transparent, not food.

    With `max_faces_per_mesh`, a mesh geom with more faces is simplified towards that many,
    for viewers that draw on the CPU: quadric error decimation collapses the edges that
    change the surface least and keeps open edges (a mesh with many stays above the cap);
    a mesh it would deform is drawn as loaded.
    """
    meshes = []
    for geom_id in range(model.ngeom):
        body_id = int(model.geom_bodyid[geom_id])
        rgba = geom_rgba(model, geom_id)
        if model.geom_group[geom_id] == COLLISION_GROUP or rgba[3] == 0.0:
            continue
        if is_food_body(model, body_id):
            continue
        local = _geom_local_mesh(model, geom_id)
        if max_faces_per_mesh is not None and len(local.faces) > max_faces_per_mesh:
            local = _simplified(local, max_faces_per_mesh)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[geom_id])
        vertices = local.vertices @ rot.reshape(3, 3).T + model.geom_pos[geom_id]
        meshes.append(
            GeomMesh(
                geom_id=geom_id,
                body_id=body_id,
                vertices_m=vertices.astype(np.float32),
                faces=np.asarray(local.faces, dtype=np.uint32),
                rgb=_rgb_255(rgba),
                opacity=float(rgba[3]),
            )
        )
    return meshes


def _simplified(mesh: trimesh.Trimesh, max_faces: int) -> trimesh.Trimesh:
    """`mesh` decimated towards `max_faces`, or as it is where decimation moved its bounding
    box by more than `SIMPLIFIED_OUTLINE_M` (a part collapsed or bulged)."""
    merged = mesh.copy()
    merged.merge_vertices()  # the faces' shared corners, or every face decimates alone
    simplified = merged.simplify_quadric_decimation(face_count=max_faces)
    shift_m = np.abs(simplified.bounds - mesh.bounds).max()
    return simplified if shift_m <= SIMPLIFIED_OUTLINE_M else mesh


def moving_body_ids(model: mujoco.MjModel) -> list[int]:
    """Bodies not welded to the world, food excepted: the ones a viewer must move."""
    return [
        body_id
        for body_id in range(1, model.nbody)
        if model.body_weldid[body_id] != 0 and not is_food_body(model, body_id)
    ]


@dataclass(frozen=True)
class FoodInstances:
    """The food pieces as one sphere mesh drawn once per piece."""

    body_ids: np.ndarray  # (N,) body of each piece
    radii_m: np.ndarray  # (N,) sphere radius of each piece
    vertices_m: np.ndarray  # unit-radius sphere
    faces: np.ndarray
    rgb: tuple[int, int, int]
    opacity: float


def food_instances(
    model: mujoco.MjModel, sphere_subdivisions: int = _SPHERE_SUBDIVISIONS
) -> FoodInstances | None:
    """The food's instanced sphere (an icosphere of 20 · 4^`sphere_subdivisions` faces), or
    None for a scene without food."""
    geom_ids = [
        geom_id
        for geom_id in range(model.ngeom)
        if is_food_body(model, int(model.geom_bodyid[geom_id]))
    ]
    if not geom_ids:
        return None
    sphere = trimesh.creation.icosphere(subdivisions=sphere_subdivisions, radius=1.0)
    rgba = geom_rgba(model, geom_ids[0])
    return FoodInstances(
        body_ids=model.geom_bodyid[geom_ids].copy(),
        radii_m=model.geom_rbound[geom_ids].astype(np.float32),
        vertices_m=sphere.vertices.astype(np.float32),
        faces=sphere.faces.astype(np.uint32),
        rgb=_rgb_255(rgba),
        opacity=float(rgba[3]),
    )


def _geom_local_mesh(model: mujoco.MjModel, geom_id: int) -> trimesh.Trimesh:
    """The geom's surface in its own frame."""
    kind = mujoco.mjtGeom(int(model.geom_type[geom_id]))
    size = model.geom_size[geom_id]
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh_id = int(model.geom_dataid[geom_id])
        vert_start, vert_count = model.mesh_vertadr[mesh_id], model.mesh_vertnum[mesh_id]
        face_start, face_count = model.mesh_faceadr[mesh_id], model.mesh_facenum[mesh_id]
        return trimesh.Trimesh(
            model.mesh_vert[vert_start : vert_start + vert_count],
            model.mesh_face[face_start : face_start + face_count],
            process=False,
        )
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=_SPHERE_SUBDIVISIONS, radius=size[0])
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        sphere = trimesh.creation.icosphere(subdivisions=_SPHERE_SUBDIVISIONS, radius=1.0)
        sphere.apply_scale(size)
        return sphere
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1])
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * size)
    if kind == mujoco.mjtGeom.mjGEOM_PLANE:
        half_x = size[0] if size[0] > 0 else PLANE_HALF_SIZE_M
        half_y = size[1] if size[1] > 0 else PLANE_HALF_SIZE_M
        plane = trimesh.creation.box(extents=(2 * half_x, 2 * half_y, _PLANE_THICKNESS_M))
        plane.apply_translation((0.0, 0.0, -_PLANE_THICKNESS_M / 2))
        return plane
    raise ValueError(f"geom {model.geom(geom_id).name or geom_id}: cannot draw type {kind.name}")


def _rgb_255(rgba: np.ndarray) -> tuple[int, int, int]:
    red, green, blue = (round(255 * float(np.clip(value, 0.0, 1.0))) for value in rgba[:3])
    return red, green, blue
