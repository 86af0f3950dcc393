"""MuJoCo geoms as meshes for the browser view: what is drawn, where, and how."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.scene_meshes import (
    COLLISION_GROUP,
    SIMPLIFIED_OUTLINE_M,
    food_instances,
    moving_body_ids,
    visible_geom_meshes,
)


@pytest.fixture(scope="module")
def scene():
    return build_scene(SceneConfig(bowl="TG", distractors=True, food_pieces=25))


def test_collision_geoms_and_food_are_not_drawn_one_by_one(scene) -> None:
    model = scene.model
    drawn = {mesh.geom_id for mesh in visible_geom_meshes(model)}
    assert not any(model.geom_group[geom_id] == COLLISION_GROUP for geom_id in drawn)
    food_bodies = set(food_instances(model).body_ids.tolist())
    assert len(food_bodies) == scene.food_count == 25
    assert not any(model.geom_bodyid[geom_id] in food_bodies for geom_id in drawn)
    assert scene.bowl_visual_geom_id in drawn
    arm_meshes = [
        mesh for mesh in visible_geom_meshes(model) if mesh.body_id in moving_body_ids(model)
    ]
    assert len(arm_meshes) >= 10  # the UR5e's visual meshes and the spoon


def test_glass_bowl_is_transparent_and_plastic_opaque(scene) -> None:
    by_geom = {mesh.geom_id: mesh for mesh in visible_geom_meshes(scene.model)}
    assert by_geom[scene.bowl_visual_geom_id].opacity == pytest.approx(scene.bowl.rgba[3])
    assert by_geom[scene.bowl_visual_geom_id].opacity < 0.5
    plastic = build_scene(SceneConfig(bowl="PS", food_pieces=0))
    assert food_instances(plastic.model) is None
    opacity = {mesh.geom_id: mesh.opacity for mesh in visible_geom_meshes(plastic.model)}
    assert opacity[plastic.bowl_visual_geom_id] == 1.0


def test_meshes_sit_where_mujoco_puts_their_geoms(scene) -> None:
    model = scene.model
    sim = FeedingSim(scene)
    sim.step(sim.joint_targets_rad + 0.2)
    data = sim.data
    boxes = [
        mesh
        for mesh in visible_geom_meshes(model)
        if model.geom_type[mesh.geom_id] == mujoco.mjtGeom.mjGEOM_BOX
    ]
    assert boxes
    for mesh in boxes:
        body_rot = data.xmat[mesh.body_id].reshape(3, 3)
        world = mesh.vertices_m @ body_rot.T + data.xpos[mesh.body_id]
        geom_rot = data.geom_xmat[mesh.geom_id].reshape(3, 3)
        in_geom = (world - data.geom_xpos[mesh.geom_id]) @ geom_rot
        np.testing.assert_allclose(
            np.abs(in_geom).max(axis=0), model.geom_size[mesh.geom_id], atol=1e-5
        )


def test_a_face_cap_simplifies_fine_meshes_and_keeps_their_shape(scene) -> None:
    model = scene.model
    full = {mesh.geom_id: mesh for mesh in visible_geom_meshes(model)}
    capped = {mesh.geom_id: mesh for mesh in visible_geom_meshes(model, max_faces_per_mesh=1000)}
    assert capped.keys() == full.keys()
    fine = [geom_id for geom_id, mesh in full.items() if len(mesh.faces) > 1000]
    assert len(fine) >= 10  # the UR5e's visual meshes have up to ~20k faces
    assert sum(len(capped[geom_id].faces) <= 1000 for geom_id in fine) >= len(fine) // 2
    for geom_id, mesh in capped.items():
        low, high = mesh.vertices_m.min(axis=0), mesh.vertices_m.max(axis=0)
        full_low, full_high = (
            full[geom_id].vertices_m.min(axis=0),
            full[geom_id].vertices_m.max(axis=0),
        )
        np.testing.assert_allclose(low, full_low, atol=SIMPLIFIED_OUTLINE_M)
        np.testing.assert_allclose(high, full_high, atol=SIMPLIFIED_OUTLINE_M)
    simplified = [
        geom_id for geom_id in fine if len(capped[geom_id].faces) < len(full[geom_id].faces)
    ]
    assert len(simplified) >= 10
    for geom_id in simplified:
        # One surface, not a scatter of loose triangles: the faces share their corners.
        assert len(capped[geom_id].vertices_m) < 2 * len(capped[geom_id].faces)
    assert sum(len(mesh.faces) for mesh in capped.values()) < 0.4 * sum(
        len(mesh.faces) for mesh in full.values()
    )


def test_food_spheres_have_the_faces_asked_for(scene) -> None:
    assert len(food_instances(scene.model, sphere_subdivisions=1).faces) == 80
    assert len(food_instances(scene.model).faces) == 320
