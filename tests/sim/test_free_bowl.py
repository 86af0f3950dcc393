"""A free bowl: it weighs what its wall does, stands still under its food, and a push moves
it, with the ground truth (box, food state) following it; a fixed bowl has no joint."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from collector.recording.types import BoxPx, FoodState, box_of_mask
from collector.sim.bowl import GLASS, POLYPROPYLENE, floor_thickness_m, material_of
from collector.sim.conditions import BOWLS, BowlSpec
from collector.sim.feeding_sim import FeedingSim
from collector.sim.food_state import food_state
from collector.sim.ik import SpoonIK
from collector.sim.render import SceneCamera
from collector.sim.scene import Scene, build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation

# The bowl masses the kinds of real bowl have (kg): a 15 cm glass bowl, 12-18 cm plastic.
_REAL_MASS_KG = {"glass": (0.35, 0.5), "polypropylene": (0.05, 0.15)}


def _wall_volume_estimate_m3(bowl: BowlSpec) -> float:
    """A sloped wall of constant thickness (frustum's lateral area times thickness) on a
    floor disc: the lathe profile without its rounded rim and bevels."""
    outer = bowl.wall_thickness_m
    slant_m = np.hypot(bowl.top_radius_m - bowl.floor_radius_m, bowl.depth_m)
    wall = np.pi * (bowl.top_radius_m + bowl.floor_radius_m + outer) * slant_m * outer
    floor = np.pi * (bowl.floor_radius_m + outer / 2) ** 2 * floor_thickness_m(bowl)
    return float(wall + floor)


@pytest.mark.parametrize("name", list(BOWLS))
def test_a_free_bowl_has_a_free_joint_and_the_mass_of_its_wall(name: str) -> None:
    bowl = BOWLS[name]
    scene = build_scene(SceneConfig(bowl=name, food_pieces=0, bowl_fixed=False))
    model = scene.model
    joint = model.body_jntadr[scene.bowl_body_id]
    assert model.body_jntnum[scene.bowl_body_id] == 1
    assert model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_FREE
    assert scene.bowl_qpos_adr == model.jnt_qposadr[joint]

    mass_kg = model.body_mass[scene.bowl_body_id]
    material = material_of(bowl)
    expected_kg = _wall_volume_estimate_m3(bowl) * material.density_kg_m3
    assert mass_kg == pytest.approx(expected_kg, rel=0.1)
    low_kg, high_kg = _REAL_MASS_KG[material.name]
    assert low_kg <= mass_kg <= high_kg
    # Inertia of a bowl: symmetric about its axis, which has the largest moment.
    inertia = np.sort(model.body_inertia[scene.bowl_body_id])
    assert inertia[0] == pytest.approx(inertia[1], rel=1e-3) and inertia[2] > inertia[1]


def test_the_glass_bowl_is_glass_and_the_plastic_bowls_polypropylene() -> None:
    assert {name: material_of(bowl) for name, bowl in BOWLS.items()} == {
        "TG": GLASS,
        "PS": POLYPROPYLENE,
        "PM": POLYPROPYLENE,
        "PL": POLYPROPYLENE,
    }


def test_a_fixed_bowl_is_part_of_the_world() -> None:
    scene = build_scene(SceneConfig(food_pieces=0))
    assert scene.model.body_jntnum[scene.bowl_body_id] == 0
    assert scene.bowl_qpos_adr is None
    np.testing.assert_array_equal(scene.T_world_bowl(scene.model.qpos0), scene.T_world_bowl())


@pytest.mark.parametrize(("bowl", "food"), [("TG", "granular"), ("PL", "liquid")])
def test_a_free_bowl_stands_still_under_its_food(bowl: str, food: str) -> None:
    scene = build_scene(SceneConfig(bowl=bowl, food=food, bowl_fixed=False, seed=1))
    sim = FeedingSim(scene)
    settled_m = scene.T_world_bowl(sim.data.qpos)[:3, 3]
    assert np.linalg.norm(settled_m - scene.T_world_bowl()[:3, 3]) < 1e-3
    sim.hold(3.0)
    T_world_bowl = scene.T_world_bowl(sim.data.qpos)
    assert np.linalg.norm(T_world_bowl[:3, 3] - settled_m) < 1e-3
    assert T_world_bowl[2, 2] > np.cos(np.deg2rad(0.5))  # upright
    assert sim.food_state().in_bowl == scene.food_count


def _bowl_box_in_render(station: SimStation) -> BoxPx | None:
    with SceneCamera(station.scene) as camera:
        geom_ids = camera.render_geom_ids(station.sim.data)
    return box_of_mask(geom_ids == station.scene.bowl_visual_geom_id)


def test_a_pushed_bowl_carries_its_food_and_its_ground_truth_box() -> None:
    scene = build_scene(
        SceneConfig(food="granular", food_pieces=60, bowl_fixed=False, seed=2, jitter_m=0.0)
    )
    with SimStation(FeedingSim(scene)) as station:
        placed_box = station.ground_truth().bowl_box
        station.sim.data.xfrc_applied[scene.bowl_body_id, :3] = [3.0, 0.0, 0.0]  # N, along +x
        station.sim.hold(0.2)
        station.sim.data.xfrc_applied[scene.bowl_body_id] = 0.0
        station.sim.hold(1.0)

        moved_m = scene.T_world_bowl(station.sim.data.qpos)[:3, 3] - scene.T_world_bowl()[:3, 3]
        assert moved_m[0] > 0.03 and abs(moved_m[1]) < 0.01
        truth = station.ground_truth()
        assert truth.food_state.in_bowl == scene.food_count
        assert truth.bowl_box.centre_px[0] < placed_box.centre_px[0] - 10  # +x is image left
        assert truth.bowl_box.iou(_bowl_box_in_render(station)) >= 0.9
        assert _placed_bowl_state(scene, station.sim).in_bowl < scene.food_count / 2


def _placed_bowl_state(scene: Scene, sim: FeedingSim) -> FoodState:
    """The food state against the bowl where it was placed, not where it is."""
    cup = scene.cup_body_id
    return food_state(
        scene,
        sim.food_positions_m,
        sim.data.xpos[cup],
        sim.data.xmat[cup].reshape(3, 3),
        scene.T_world_bowl(),
    )


def test_the_spoon_striking_the_rim_at_p2_pushes_a_free_bowl() -> None:
    """The baseline's straight move at P2 hits the rim: a fixed bowl stops the spoon, a free
    one slides away from it."""
    ik = SpoonIK()
    moved_m = {}
    for fixed in (True, False):
        scene = build_scene(SceneConfig(position="P2", food_pieces=0, bowl_fixed=fixed))
        sim = FeedingSim(scene, settle_s=0.0)
        start_m, rotation = ik.site_pose(sim.joint_targets_rad)
        goal_m = np.array([*scene.bowl_xy_m, floor_thickness_m(scene.bowl) + 0.02])
        targets_rad = sim.joint_targets_rad
        for tick in range(180):
            position_m = start_m + (goal_m - start_m) * (tick + 1) / 180
            targets_rad = ik.solve(targets_rad, position_m, rotation, sim.control_period_s)
            sim.step(targets_rad)
        shift_m = scene.T_world_bowl(sim.data.qpos)[:2, 3] - scene.bowl_xy_m
        moved_m[fixed] = float(np.linalg.norm(shift_m))
    assert moved_m[True] == 0.0
    assert moved_m[False] > 0.02


def test_bowl_fixed_travels_in_the_scene_metadata_and_older_metadata_means_fixed() -> None:
    config = SceneConfig(bowl_fixed=False)
    assert config.to_dict()["bowl_fixed"] is False
    assert SceneConfig.from_dict(config.to_dict()) == config
    older = {key: value for key, value in config.to_dict().items() if key != "bowl_fixed"}
    assert SceneConfig.from_dict(older).bowl_fixed is True
