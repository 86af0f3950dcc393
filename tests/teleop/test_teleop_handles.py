"""The handles and the jog keys without a browser: what each one does to the cup, on a real
viser server and real MuJoCo physics, and what the page's legend says it does."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import viser

from collector.sim.cup_frame import CupAngles, cup_angles, cup_rotation
from collector.sim.feeding_sim import FeedingSim
from collector.sim.geometry import rotation_x
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.spoon import CUP_CENTER_SITE
from collector.sim.station import SimStation
from collector.teleop.controller import TeleopController
from collector.teleop.handles import (
    AXIS_COLORS,
    Handle,
    HandleDrag,
    HandlesConfig,
    TeachHandles,
    ring_base_rotation,
)
from collector.teleop.jog import DEFAULT_JOG_STEP, Jog, JogAxis, JogChange, jogged_pose
from collector.teleop.limits import BowlKeepOut, WorkspaceLimits
from collector.teleop.teach_panel import jog_keys_markdown, legend_markdown


@pytest.fixture(scope="module")
def scene():
    return build_scene(SceneConfig(food_pieces=10))


@pytest.fixture
def controller(scene) -> TeleopController:
    return TeleopController(
        SimStation(FeedingSim(scene)), SpoonIK(), bowl=BowlKeepOut.of_scene(scene)
    )


@pytest.fixture(scope="module")
def handles() -> Iterator[TeachHandles]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield TeachHandles(server, HandlesConfig(), on_release=lambda: None)
    server.stop()


def cup_pose(controller: TeleopController) -> tuple[np.ndarray, np.ndarray]:
    station = controller.station
    assert isinstance(station, SimStation)
    data, site = station.sim.data, station.sim.model.site(CUP_CENTER_SITE).id
    return data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()


def settle(controller: TeleopController, ticks: int = 90) -> None:
    for _ in range(ticks):
        controller.tick()
    station = controller.station
    assert isinstance(station, SimStation)
    station.sim.hold(0.3)


def drag(handle: Handle, position_m: np.ndarray, rot: np.ndarray) -> HandleDrag:
    return HandleDrag(handle, np.asarray(position_m, dtype=float), rot, 0.0, released=True)


def test_the_legend_names_each_arrow_colour_and_where_it_moves_the_cup() -> None:
    legend = legend_markdown()
    red, green, blue = AXIS_COLORS
    assert f"color:{red}\">■ red</span> arrow | to the robot's right (+x)" in legend
    assert f'color:{green}">■ green</span> arrow | away from the robot (+y)' in legend
    assert f'color:{blue}">■ blue</span> arrow | up (+z)' in legend
    assert f'color:{red}">■ red</span> arc | tilt' in legend
    keys = jog_keys_markdown()
    for jog in (*Jog, *JogChange):
        assert f"| {jog.hotkey} /" in keys or f"/ {jog.hotkey} |" in keys
        assert jog.label in keys


@pytest.mark.parametrize(
    ("axis", "legend_direction"),
    [(0, "to the robot's right"), (1, "away from the robot"), (2, "up")],
)
def test_an_arrow_drag_moves_the_physical_cup_along_its_table_axis(
    controller: TeleopController, handles: TeachHandles, axis: int, legend_direction: str
) -> None:
    """The arrows are the table's axes whatever the cup's tilt: a drag of an arrow's handle
    point by 4 cm moves the physical cup 4 cm that way, the rotation untouched."""
    assert legend_direction in legend_markdown().split("\n")[4 + axis]
    pos_m = controller.goal_pose[0]
    tilted = cup_rotation(CupAngles(np.deg2rad(-60.0), np.deg2rad(35.0), 0.0))
    controller.set_goal_pose(pos_m, tilted)
    settle(controller)
    start_m, start_rot = cup_pose(controller)
    handles.place(*controller.goal_pose)
    anchor_m = controller.goal_pose[0] + np.asarray(handles.config.offset_m)
    dragged = anchor_m + 0.04 * np.eye(3)[axis]
    goal_m, goal_rot = handles.goal_from(drag(Handle.MOVE, dragged, np.eye(3)), controller.limits)
    controller.set_goal_pose(goal_m, goal_rot)
    settle(controller)
    end_m, end_rot = cup_pose(controller)
    np.testing.assert_allclose(end_m - start_m, 0.04 * np.eye(3)[axis], atol=0.003)
    assert np.abs(end_rot - start_rot).max() < 0.02


def test_the_tilt_ring_changes_the_pitch_only(
    controller: TeleopController, handles: TeachHandles
) -> None:
    """Turning the tilt ring by +10° about its axis (minus the lateral axis) tips the cup's
    tip 10° down: the heading and the roll stay."""
    pos_m, rot = controller.goal_pose
    handles.place(pos_m, rot)
    base = ring_base_rotation(Handle.TILT, rot)
    turned = base @ rotation_x(np.deg2rad(10.0))  # about the ring's own x axis
    _, goal_rot = handles.goal_from(drag(Handle.TILT, pos_m, turned), controller.limits)
    before, after = cup_angles(rot), cup_angles(goal_rot)
    assert np.rad2deg(after.pitch_rad - before.pitch_rad) == pytest.approx(10.0, abs=1e-6)
    assert after.heading_rad == pytest.approx(before.heading_rad, abs=1e-9)
    assert after.roll_rad == pytest.approx(before.roll_rad, abs=1e-9)
    controller.set_goal_pose(pos_m, goal_rot)
    settle(controller)
    physical = cup_angles(cup_pose(controller)[1])
    assert np.rad2deg(physical.pitch_rad - before.pitch_rad) == pytest.approx(10.0, abs=1.5)


def test_a_tilt_past_its_limit_is_held_at_the_limit(
    controller: TeleopController, handles: TeachHandles
) -> None:
    pos_m, rot = controller.goal_pose
    handles.place(pos_m, rot)
    base = ring_base_rotation(Handle.TILT, rot)
    turned = base @ rotation_x(np.deg2rad(80.0))
    _, goal_rot = handles.goal_from(drag(Handle.TILT, pos_m, turned), controller.limits)
    assert cup_angles(goal_rot).pitch_rad == pytest.approx(controller.limits.max_pitch_rad)


def test_the_turn_ring_changes_the_heading_only(
    controller: TeleopController, handles: TeachHandles
) -> None:
    pos_m, rot = controller.goal_pose
    handles.place(pos_m, rot)
    base = ring_base_rotation(Handle.TURN, rot)
    cos, sin = np.cos(np.deg2rad(-25.0)), np.sin(np.deg2rad(-25.0))
    turned = base @ np.array([[cos, -sin, 0.0], [sin, cos, 0.0], [0.0, 0.0, 1.0]])
    _, goal_rot = handles.goal_from(drag(Handle.TURN, pos_m, turned), controller.limits)
    before, after = cup_angles(rot), cup_angles(goal_rot)
    assert np.rad2deg(after.heading_rad - before.heading_rad) == pytest.approx(-25.0, abs=1e-6)
    assert after.pitch_rad == pytest.approx(before.pitch_rad, abs=1e-9)


def test_cup_angles_invert_cup_rotation() -> None:
    for angles in (CupAngles(-1.2, 0.5, 0.3), CupAngles(2.0, -0.6, -0.9), CupAngles(0, 0, 0)):
        rot = cup_rotation(angles)
        np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
        back = cup_angles(rot)
        np.testing.assert_allclose(
            [back.heading_rad, back.pitch_rad, back.roll_rad],
            [angles.heading_rad, angles.pitch_rad, angles.roll_rad],
            atol=1e-12,
        )


def test_the_start_pose_points_the_tip_at_the_robot_tilted_30_degrees(
    controller: TeleopController,
) -> None:
    angles = cup_angles(controller.goal_pose[1])
    assert np.rad2deg(angles.heading_rad) == pytest.approx(-90.0, abs=0.1)
    assert np.rad2deg(angles.pitch_rad) == pytest.approx(30.0, abs=0.1)
    assert angles.roll_rad == pytest.approx(0.0, abs=1e-3)


@pytest.mark.parametrize(
    "jog", [jog for jog in Jog if jog.axis in (JogAxis.X, JogAxis.Y, JogAxis.Z)]
)
def test_a_translation_jog_moves_one_step_along_its_table_axis(jog: Jog) -> None:
    rot = cup_rotation(CupAngles(-1.0, 0.4, 0.1))
    pos_m = np.array([0.1, 0.5, 0.2])
    moved_m, moved_rot = jogged_pose(jog, DEFAULT_JOG_STEP, pos_m, rot)
    axis = {JogAxis.X: 0, JogAxis.Y: 1, JogAxis.Z: 2}[jog.axis]
    np.testing.assert_allclose(
        moved_m - pos_m, jog.sign * DEFAULT_JOG_STEP.length_m * np.eye(3)[axis]
    )
    np.testing.assert_array_equal(moved_rot, rot)
    assert ("robot's right" in jog.label) == (jog is Jog.RIGHT)


def test_tilt_jogs_turn_the_pitch_one_step_each_way() -> None:
    rot = cup_rotation(CupAngles(-1.0, 0.4, 0.1))
    for jog, sign in ((Jog.TIP_DOWN, 1), (Jog.TIP_UP, -1)):
        _, moved_rot = jogged_pose(jog, DEFAULT_JOG_STEP, np.zeros(3), rot)
        angles = cup_angles(moved_rot)
        assert angles.pitch_rad == pytest.approx(0.4 + sign * DEFAULT_JOG_STEP.angle_rad)
        assert (angles.heading_rad, angles.roll_rad) == pytest.approx((-1.0, 0.1))


def test_a_jog_moves_the_physical_cup_one_step(controller: TeleopController) -> None:
    start_m, _ = cup_pose(controller)
    controller.set_goal_pose(*jogged_pose(Jog.TOWARDS, DEFAULT_JOG_STEP, *controller.goal_pose))
    settle(controller, ticks=30)
    np.testing.assert_allclose(
        cup_pose(controller)[0] - start_m, [0.0, -DEFAULT_JOG_STEP.length_m, 0.0], atol=0.002
    )


def test_jogs_past_a_limit_are_refused_with_the_limit_named(
    controller: TeleopController,
) -> None:
    limits: WorkspaceLimits = controller.limits
    pos_m, rot = controller.goal_pose
    assert controller.limit_broken(pos_m, rot) is None
    low_m = np.array([pos_m[0], pos_m[1], limits.min_height_m - 0.001])
    assert controller.limit_broken(low_m, rot) == "below the table top"
    far_m = np.array([0.0, limits.max_reach_m + 0.05, 0.3])
    assert "reach" in str(controller.limit_broken(far_m, rot))
    tipped = cup_rotation(CupAngles(-np.pi / 2, limits.max_pitch_rad + 0.01, 0.0))
    assert "tip down" in str(controller.limit_broken(pos_m, tipped))
