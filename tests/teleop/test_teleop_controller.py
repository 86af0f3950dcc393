"""The teleop controller without a browser: handle goals in, real MuJoCo physics out."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from collector.sim.cup_frame import cup_angles
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import BRANCH_REASONS, SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.spoon import CUP_CENTER_SITE
from collector.sim.station import SimStation
from collector.teleop.controller import TeleopController
from collector.teleop.limits import (
    BowlKeepOut,
    BowlRegion,
    WorkspaceLimits,
    clamp_position,
    quat_to_rotation,
    step_towards,
)


@pytest.fixture(scope="module")
def scene():
    return build_scene(SceneConfig(food_pieces=10))


@pytest.fixture
def controller(scene) -> TeleopController:
    return TeleopController(SimStation(FeedingSim(scene)), SpoonIK())


def sim_of(controller: TeleopController) -> FeedingSim:
    """The physics behind the controller's station, to measure where the cup really is."""
    station = controller.station
    assert isinstance(station, SimStation)
    return station.sim


def cup_position_m(controller: TeleopController) -> np.ndarray:
    sim = sim_of(controller)
    return sim.data.site_xpos[sim.model.site(CUP_CENTER_SITE).id].copy()


def distance_to_polyline_m(point: np.ndarray, polyline: np.ndarray) -> float:
    starts, ends = polyline[:-1], polyline[1:]
    segment = ends - starts
    length_sq = np.maximum((segment**2).sum(axis=1), 1e-18)
    fraction = np.clip(((point - starts) * segment).sum(axis=1) / length_sq, 0.0, 1.0)
    return float(np.linalg.norm(starts + segment * fraction[:, None] - point, axis=1).min())


def joint_steps_rad(controller: TeleopController, ticks: int) -> np.ndarray:
    steps = []
    for _ in range(ticks):
        before = controller.station.joint_targets_rad
        steps.append(np.abs(controller.tick() - before).max())
    return np.array(steps)


def test_dragged_path_is_followed_by_the_physical_spoon(controller: TeleopController) -> None:
    start_m, rot = controller.goal_pose
    fractions = np.linspace(0.0, 1.0, 150)
    path_m = start_m + np.stack(
        [0.10 * fractions, 0.05 * np.sin(np.pi * fractions), -0.15 * fractions], axis=1
    )
    off_path_m, ik_error_m = [], []
    for goal_m in path_m:
        controller.set_goal_pose(goal_m, rot)
        q_target = controller.tick()
        ik_error_m.append(np.linalg.norm(controller.ik.site_pose(q_target)[0] - goal_m))
        off_path_m.append(distance_to_polyline_m(cup_position_m(controller), path_m))
    sim_of(controller).hold(0.6)
    assert max(ik_error_m) < 0.001  # the joint targets put the cup on the goal every tick
    assert max(off_path_m) < 0.004  # the servoed arm lags along the path, never off it
    assert np.linalg.norm(cup_position_m(controller) - path_m[-1]) < 0.003


def test_target_through_the_table_is_clamped_without_jumps(controller: TeleopController) -> None:
    _, rot = controller.goal_pose
    clamped = controller.set_goal_pose(np.array([0.0, 0.5, -0.2]), rot)
    assert clamped[2] == pytest.approx(controller.limits.min_height_m)
    steps = joint_steps_rad(controller, 120)
    assert steps.max() <= controller.ik.config.max_joint_speed_rad_s / 60.0 + 1e-9
    assert cup_position_m(controller)[2] > 0.0
    assert sim_of(controller).is_finite()


def test_unreachable_target_is_clamped_to_reach_without_jumps(
    controller: TeleopController,
) -> None:
    _, rot = controller.goal_pose
    limits = controller.limits
    clamped = controller.set_goal_pose(np.array([0.0, 2.5, 0.3]), rot)
    assert np.linalg.norm(clamped - np.array(limits.shoulder_m)) == pytest.approx(
        limits.max_reach_m
    )
    steps = joint_steps_rad(controller, 240)
    assert steps.max() <= controller.ik.config.max_joint_speed_rad_s / 60.0 + 1e-9
    assert np.linalg.norm(cup_position_m(controller) - clamped) < 0.005


def test_command_moves_at_bounded_speed_towards_a_far_goal(controller: TeleopController) -> None:
    start_m, rot = controller.goal_pose
    controller.set_goal_pose(start_m + np.array([0.3, 0.0, -0.2]), rot)
    limits = controller.limits
    previous_m = controller.command_pose[0]
    for _ in range(10):
        controller.tick()
        moved_m = np.linalg.norm(controller.command_pose[0] - previous_m)
        assert moved_m == pytest.approx(limits.max_speed_m_s / 60.0)
        previous_m = controller.command_pose[0]


def test_joint_goal_moves_joints_at_bounded_speed(controller: TeleopController) -> None:
    goal = controller.station.joint_targets_rad + np.array([0.5, 0.0, 0.0, 0.0, 0.0, -0.3])
    controller.set_joint_goal(goal)
    steps = joint_steps_rad(controller, 30)
    assert steps.max() <= controller.ik.config.max_joint_speed_rad_s / 60.0 + 1e-9
    np.testing.assert_allclose(controller.station.joint_targets_rad, goal, atol=1e-9)
    pos_m, _ = controller.ik.site_pose(goal)
    np.testing.assert_allclose(controller.goal_pose[0], pos_m, atol=1e-9)


def test_clamp_keeps_workspace_points_and_moves_others_inside() -> None:
    limits = WorkspaceLimits()
    inside = np.array([0.1, 0.5, 0.2])
    np.testing.assert_array_equal(clamp_position(inside, limits), inside)
    below_base = clamp_position(np.array([0.0, 0.0, -0.5]), limits)
    assert np.hypot(below_base[0], below_base[1]) == pytest.approx(limits.min_radius_m)
    assert below_base[2] == pytest.approx(limits.min_height_m)


def test_step_towards_turns_at_bounded_angular_speed() -> None:
    limits = WorkspaceLimits()
    pos = np.zeros(3)
    half_turn = np.diag([-1.0, -1.0, 1.0])  # 180° about z
    _, rot = step_towards(pos, np.eye(3), pos, half_turn, 0.1, limits)
    angle_rad = np.arccos(np.clip((np.trace(rot) - 1.0) / 2.0, -1.0, 1.0))
    assert angle_rad == pytest.approx(limits.max_angular_speed_rad_s * 0.1)


def test_tilting_the_gizmo_tilts_the_physical_cup(controller: TeleopController) -> None:
    pos_m, rot = controller.goal_pose
    tilt = np.array(
        [[1.0, 0.0, 0.0], [0.0, np.cos(0.4), -np.sin(0.4)], [0.0, np.sin(0.4), np.cos(0.4)]]
    )
    goal_rot = rot @ tilt  # 0.4 rad about the cup's own x axis: tip up or down
    controller.set_goal_pose(pos_m, goal_rot)
    steps = joint_steps_rad(controller, 90)
    sim = sim_of(controller)
    sim.hold(0.5)
    cup_rot = sim.data.site_xmat[sim.model.site(CUP_CENTER_SITE).id].reshape(3, 3)
    error_rad = np.arccos(np.clip((np.trace(goal_rot.T @ cup_rot) - 1.0) / 2.0, -1.0, 1.0))
    assert error_rad < np.deg2rad(1.5)
    assert np.linalg.norm(cup_position_m(controller) - pos_m) < 0.003
    assert steps.max() <= controller.ik.config.max_joint_speed_rad_s / 60.0 + 1e-9


def branch_signs(controller: TeleopController, q_rad: np.ndarray) -> np.ndarray:
    return np.sign(controller.ik.branch(q_rad).distances())


def rotation_of_vector(rotation_vector: np.ndarray) -> np.ndarray:
    angle_rad = float(np.linalg.norm(rotation_vector))
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(rotation_vector) / angle_rad, angle_rad)
    return quat_to_rotation(quat)


def hold_test(
    controller: TeleopController, goal_m: np.ndarray, goal_rot: np.ndarray, singularity: int
) -> None:
    """Followed at the controller's speed limits by plain differential IK, the goal takes the
    arm through singularity `singularity` (0 shoulder, 1 elbow, 2 wrist) into another IK
    branch; the controller holds it short of that, on its branch, says why, and lets go when
    the goal goes back."""
    ik, station, limits = controller.ik, controller.station, controller.limits
    start_pos_m, start_rot = controller.goal_pose
    start_signs = branch_signs(controller, station.joint_targets_rad)
    controller.set_goal_pose(goal_m, goal_rot)
    clamped_m, clamped_rot = controller.goal_pose
    q_rad, pos_m, rot = station.joint_targets_rad, start_pos_m, start_rot
    crossed = False
    for _ in range(300):
        pos_m, rot = step_towards(pos_m, rot, clamped_m, clamped_rot, 1.0 / 60.0, limits)
        q_rad = ik.solve(q_rad, pos_m, rot, 1.0 / 60.0)
        crossed |= branch_signs(controller, q_rad)[singularity] != start_signs[singularity]
    assert crossed

    steps_rad, distances = [], []
    for _ in range(300):
        before = station.joint_targets_rad
        after = controller.tick()
        steps_rad.append(np.abs(after - before).max())
        distances.append(ik.branch(after).distances())
    margins = (ik.margins.shoulder_m, ik.margins.elbow, ik.margins.wrist)
    assert controller.hold_reason == BRANCH_REASONS[singularity]
    assert max(steps_rad) <= ik.config.max_joint_speed_rad_s / 60.0 + 1e-9
    assert np.all(np.sign(distances) == start_signs)
    assert np.abs(np.array(distances)[:, singularity]).min() >= margins[singularity]
    np.testing.assert_array_equal(
        branch_signs(controller, station.joint_positions_rad), start_signs
    )
    held_pos_m, held_rot = controller.goal_pose  # the nearest reachable pose, not the goal
    command_pos_m, command_rot = controller.command_pose
    np.testing.assert_allclose(held_pos_m, command_pos_m)
    np.testing.assert_allclose(held_rot, command_rot)
    assert np.linalg.norm(held_pos_m - clamped_m) + np.abs(held_rot - clamped_rot).max() > 0.01

    controller.set_goal_pose(start_pos_m, start_rot)
    for _ in range(300):
        controller.tick()
    assert controller.hold_reason is None
    assert np.linalg.norm(cup_position_m(controller) - start_pos_m) < 0.005


def test_a_drag_behind_the_robot_is_held_before_the_shoulder_flips(
    controller: TeleopController,
) -> None:
    hold_test(controller, np.array([0.0, -0.5, 0.3]), controller.goal_pose[1], singularity=0)


@pytest.mark.parametrize(
    ("goal_m", "rotation_vector", "singularity"),
    [
        ((-0.357, 0.714, 0.213), (0.24, -2.2, -1.07), 1),  # the elbow would straighten
        ((-0.341, 0.402, 0.481), (2.34, -1.78, -0.07), 2),  # the wrist would flip
    ],
)
def test_a_large_turn_and_move_is_held_before_the_arm_flips(
    scene, goal_m: tuple[float, ...], rotation_vector: tuple[float, ...], singularity: int
) -> None:
    """Turns as a stray ring drag with roll and yaw unlocked might ask (tilt and roll limits
    wide, so the goal is exactly the one asked for)."""
    any_angle = WorkspaceLimits(
        min_pitch_rad=np.deg2rad(-89.9), max_pitch_rad=np.deg2rad(89.9), max_roll_rad=np.pi
    )
    controller = TeleopController(SimStation(FeedingSim(scene)), SpoonIK(), any_angle)
    goal_rot = rotation_of_vector(np.array(rotation_vector)) @ controller.goal_pose[1]
    hold_test(controller, np.array(goal_m), goal_rot, singularity)


def test_branch_distances_factor_the_jacobian_determinant(controller: TeleopController) -> None:
    """The three distances are the arm's singularities: their product, times the upper arm
    and forearm lengths, is the 6x6 Jacobian's determinant, at any joint vector."""
    ik = controller.ik
    model, data = ik.model, mujoco.MjData(ik.model)
    site = model.site(CUP_CENTER_SITE).id
    for q_rad in np.random.default_rng(3).uniform(-np.pi, np.pi, (20, 6)):
        data.qpos[:6] = q_rad
        mujoco.mj_forward(model, data)
        jac_pos, jac_rot = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jac_pos, jac_rot, site)
        det = np.linalg.det(np.vstack([jac_pos, jac_rot])[:, :6])
        shoulder_m, elbow, wrist = ik.branch(q_rad).distances()
        lengths_m2 = model.body("forearm_link").pos[2] * model.body("wrist_1_link").pos[2]
        assert det == pytest.approx(lengths_m2 * shoulder_m * elbow * wrist, rel=1e-6, abs=1e-12)


def test_a_drag_into_the_bowl_wall_is_clamped_and_never_passes_through_it(scene) -> None:
    """Lowered into the bowl, the cup is dragged 2 cm into the wall: it stops clear of it,
    inside. Dragged far out through the wall, it slides up along the wall and leaves over
    the rim, never through the wall. Dragged below the floor, it stops on it."""
    bowl = BowlKeepOut.of_scene(scene)
    controller = TeleopController(SimStation(FeedingSim(scene)), SpoonIK(), bowl=bowl)
    _, rot = controller.goal_pose
    pitch_rad = cup_angles(rot).pitch_rad

    def bowl_point(towards_robot_m: float, z_m: float) -> np.ndarray:
        return np.array([scene.bowl_xy_m[0], scene.bowl_xy_m[1] - towards_robot_m, z_m])

    def regions_on_the_way(goal_m: np.ndarray, ticks: int) -> list[BowlRegion]:
        controller.set_goal_pose(goal_m, rot)
        regions = []
        for _ in range(ticks):
            before_m = controller.command_pose[0]
            controller.tick()
            after_m = controller.command_pose[0]
            # a step, and at most a step more where the wall's surface meets the rim's plane
            assert np.linalg.norm(after_m - before_m) <= 2 * controller.limits.max_speed_m_s / 60
            regions.append(bowl.region(after_m))
        return regions

    low_z_m = bowl.floor_min_z_m(pitch_rad) + 0.01
    regions_on_the_way(bowl_point(0.0, bowl.rim_z_m + 0.06), 90)
    assert regions_on_the_way(bowl_point(0.0, low_z_m), 90)[-1] is BowlRegion.INSIDE

    wall_m = bowl_point(bowl.floor_radius_m + 0.02, low_z_m)  # 2 cm into the wall
    assert controller.limit_broken(wall_m, rot) == "into the bowl's wall (lift it over the rim)"
    clamped_m = controller.set_goal_pose(wall_m, rot)
    assert bowl.region(clamped_m) is BowlRegion.INSIDE
    assert clamped_m[2] == pytest.approx(low_z_m)
    assert set(regions_on_the_way(wall_m, 60)) == {BowlRegion.INSIDE}
    np.testing.assert_allclose(controller.command_pose[0], clamped_m, atol=1e-6)

    far_m = bowl_point(0.3, low_z_m)  # far out, through the wall: nearest is over the rim
    regions = regions_on_the_way(far_m, 240)
    assert BowlRegion.WALL not in regions and BowlRegion.OUTSIDE not in regions
    assert regions[-1] is BowlRegion.ABOVE
    np.testing.assert_allclose(controller.command_pose[0][:2], far_m[:2], atol=1e-6)
    assert regions_on_the_way(far_m, 60)[-1] is BowlRegion.OUTSIDE  # now down beside it

    regions_on_the_way(bowl_point(0.0, bowl.rim_z_m + 0.06), 120)
    regions_on_the_way(bowl_point(0.0, low_z_m), 120)
    assert controller.limit_broken(bowl_point(0.0, 0.008), rot) == "through the bowl's floor"
    floor_m = controller.set_goal_pose(bowl_point(0.0, 0.008), rot)
    assert floor_m[2] == pytest.approx(bowl.floor_min_z_m(pitch_rad))
    for _ in range(60):
        controller.tick()
    assert cup_position_m(controller)[2] > bowl.floor_z_m  # the physical cup too
