"""Kitchen distractors from the paper's robustness test: water bottle, apple, jelly jar, knife.

They are static props placed on the table clear of the bowl, of the spoon's way to it, and
of the camera's line of sight to it.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from collector.sim import collision

_FOOTPRINT_RADIUS_M = {"water_bottle": 0.035, "apple": 0.042, "jelly_jar": 0.042, "knife": 0.11}
_CANDIDATE_SPOTS_M = np.array(
    [
        (x, y)
        for x in (-0.50, -0.32, -0.14, 0.04, 0.22, 0.40, 0.58)
        for y in (0.22, 0.42, 0.62, 0.80)
    ]
)
_ROBOT_BASE_CLEARANCE_M = 0.22


def place_distractors(
    props: tuple[str, ...],
    bowl_xy_m: np.ndarray,
    bowl_radius_m: float,
    start_tip_xy_m: np.ndarray,
    camera_xy_m: np.ndarray,
    in_view: Callable[[np.ndarray], bool],
    rng: np.random.Generator,
) -> dict[str, np.ndarray]:
    """Pick a free table spot (x, y) in the camera's view for each of `props` (names of
    `conditions.DISTRACTORS`), deterministic for `rng`; a prop with no free spot is left out."""
    spots = _CANDIDATE_SPOTS_M[rng.permutation(len(_CANDIDATE_SPOTS_M))]
    placed: dict[str, np.ndarray] = {}
    taken: list[tuple[np.ndarray, float]] = [(bowl_xy_m, bowl_radius_m + 0.04)]
    for name in props:
        footprint = _FOOTPRINT_RADIUS_M[name]
        for spot in spots:
            clear_of_taken = all(
                np.linalg.norm(spot - center) > radius + footprint for center, radius in taken
            )
            clear = (
                clear_of_taken
                and in_view(spot)
                and np.linalg.norm(spot) > _ROBOT_BASE_CLEARANCE_M + footprint
                and _distance_to_segment(spot, start_tip_xy_m, bowl_xy_m) > footprint + 0.08
                and _distance_to_segment(spot, bowl_xy_m, camera_xy_m) > footprint + bowl_radius_m
            )
            if clear:
                placed[name] = spot
                taken.append((spot, footprint))
                break
    return placed


def _distance_to_segment(point: np.ndarray, start: np.ndarray, end: np.ndarray) -> float:
    direction = end - start
    fraction = np.clip((point - start) @ direction / max(direction @ direction, 1e-12), 0, 1)
    return float(np.linalg.norm(point - (start + fraction * direction)))


def add_distractors(spec: mujoco.MjSpec, spots_m: dict[str, np.ndarray], yaw_rad: float) -> None:
    """Add each named distractor as a static body at its spot on the table top."""
    materials = {
        "bottle_plastic": (0.75, 0.88, 0.97, 0.45),
        "bottle_cap": (0.15, 0.35, 0.85, 1.0),
        "apple_skin": (0.78, 0.08, 0.08, 1.0),
        "apple_stem": (0.35, 0.22, 0.10, 1.0),
        "jar_jelly": (0.85, 0.45, 0.08, 0.9),
        "jar_lid": (0.80, 0.70, 0.25, 1.0),
        "knife_blade": (0.80, 0.80, 0.82, 1.0),
        "knife_handle": (0.10, 0.08, 0.07, 1.0),
    }
    for name, rgba in materials.items():
        spec.add_material(name=name, rgba=list(rgba), specular=0.5, shininess=0.5)
    builders = {
        "water_bottle": _water_bottle,
        "apple": _apple,
        "jelly_jar": _jelly_jar,
        "knife": _knife,
    }
    for name, spot in spots_m.items():
        body = spec.worldbody.add_body(
            name=f"distractor_{name}",
            pos=[spot[0], spot[1], 0.0],
            quat=[np.cos(yaw_rad / 2), 0, 0, np.sin(yaw_rad / 2)],
        )
        for geom in builders[name](body):
            collision.assign(geom, collision.ENVIRONMENT)


def _water_bottle(body: mujoco.MjsBody) -> list[mujoco.MjsGeom]:
    cylinder = mujoco.mjtGeom.mjGEOM_CYLINDER
    return [
        body.add_geom(
            type=cylinder, size=[0.033, 0.085, 0], pos=[0, 0, 0.085], material="bottle_plastic"
        ),
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
            size=[0.033, 0.033, 0.03],
            pos=[0, 0, 0.17],
            material="bottle_plastic",
        ),
        body.add_geom(
            type=cylinder, size=[0.015, 0.012, 0], pos=[0, 0, 0.205], material="bottle_cap"
        ),
    ]


def _apple(body: mujoco.MjsBody) -> list[mujoco.MjsGeom]:
    return [
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
            size=[0.04, 0.04, 0.036],
            pos=[0, 0, 0.036],
            material="apple_skin",
        ),
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=[0.0025, 0.008, 0],
            pos=[0.002, 0, 0.077],
            material="apple_stem",
        ),
    ]


def _jelly_jar(body: mujoco.MjsBody) -> list[mujoco.MjsGeom]:
    cylinder = mujoco.mjtGeom.mjGEOM_CYLINDER
    return [
        body.add_geom(
            type=cylinder, size=[0.04, 0.045, 0], pos=[0, 0, 0.045], material="jar_jelly"
        ),
        body.add_geom(type=cylinder, size=[0.042, 0.008, 0], pos=[0, 0, 0.098], material="jar_lid"),
    ]


def _knife(body: mujoco.MjsBody) -> list[mujoco.MjsGeom]:
    box = mujoco.mjtGeom.mjGEOM_BOX
    return [
        body.add_geom(
            type=box, size=[0.06, 0.009, 0.0012], pos=[0.05, 0, 0.0012], material="knife_blade"
        ),
        body.add_geom(
            type=box, size=[0.045, 0.008, 0.006], pos=[-0.055, 0, 0.006], material="knife_handle"
        ),
    ]
