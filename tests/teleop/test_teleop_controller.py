"""The teleop controller without a browser: gizmo goals in, real MuJoCo physics out."""

from __future__ import annotations

import numpy as np
import pytest

from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.spoon import CUP_CENTER_SITE
from collector.sim.station import SimStation
from collector.teleop.controller import TeleopController
from collector.teleop.limits import WorkspaceLimits, clamp_position, step_towards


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
