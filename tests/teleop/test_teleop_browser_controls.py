"""The teaching controls in a real headless Chromium: the legend and the key list are on the
page, a jog key moves the physical cup one step the way the list says, a jog past a limit is
refused on the page, the tilt arc tips the cup, a drag that would flip the arm is held and
the page says so, and with the view locked a drag off the handles leaves the view still.
"""

from __future__ import annotations

import numpy as np
import pytest
from playwright.sync_api import Page

from collector.sim.cup_frame import cup_angles
from collector.teleop.jog import DEFAULT_JOG_STEP, Jog
from collector.teleop.server import TeleopServer
from tests.teleop_browser_helpers import (
    drag_move_arrow,
    drag_tilt_arc,
    open_teleop_page,
    wait_for,
)

TILT_RAD = 0.25  # the tilt arc's drag, tip down
BEHIND_THE_ROBOT_M = -1.0  # along the green arrow (+y): from in front of the robot to behind it


def physical_cup_m(server: TeleopServer) -> np.ndarray:
    session = server.session
    return session.controller.ik.site_pose(session.station.joint_positions_rad)[0]


def arm_still(server: TeleopServer) -> bool:
    goal_m = server.session.controller.goal_pose[0]
    return bool(np.linalg.norm(physical_cup_m(server) - goal_m) < 0.001)


@pytest.mark.browser
def test_jog_keys_move_the_cup_as_the_page_lists_them(server: TeleopServer, page: Page) -> None:
    open_teleop_page(page, server)
    page.get_by_text("Teach: handles and keys").wait_for(timeout=60_000)
    legend_row = page.get_by_role("row", name="red arrow")
    assert "to the robot's right (+x)" in legend_row.inner_text()
    key_row = page.get_by_role("row", name=f"{Jog.AWAY.hotkey} / {Jog.TOWARDS.hotkey}")
    assert "away from the robot" in key_row.inner_text()

    wait_for(lambda: arm_still(server), "the arm to settle")
    start_m = physical_cup_m(server)
    page.keyboard.press(Jog.AWAY.hotkey)
    wait_for(lambda: server.session.controller.goal_pose[0][1] > start_m[1] + 0.005, "the jog")
    wait_for(lambda: arm_still(server), "the arm to follow the jog")
    moved_m = physical_cup_m(server) - start_m
    np.testing.assert_allclose(moved_m, [0.0, DEFAULT_JOG_STEP.length_m, 0.0], atol=0.002)

    limits = server.session.controller.limits
    start_pitch_rad = cup_angles(server.session.controller.goal_pose[1]).pitch_rad
    allowed = int((limits.max_pitch_rad - start_pitch_rad) // DEFAULT_JOG_STEP.angle_rad + 1e-9)
    for _ in range(allowed + 1):  # the last press would tilt past the limit
        page.keyboard.press(Jog.TIP_DOWN.hotkey)
    refusal = page.get_by_text("Jog refused (tilt: tip down (dig in)): tilted past 75° tip down")
    refusal.wait_for(timeout=30_000)
    # Where the accepted steps end: the arm may still be going through the queued ones.
    pitch_rad = cup_angles(server.session.controller.queued_pose[1]).pitch_rad
    assert pitch_rad == pytest.approx(start_pitch_rad + allowed * DEFAULT_JOG_STEP.angle_rad)

    heading_rad = cup_angles(server.session.controller.goal_pose[1]).heading_rad
    page.keyboard.press(Jog.TURN_LEFT.hotkey)  # turning is off by default
    page.get_by_text("turning is off: tick “Allow turning (yaw)”").wait_for(timeout=30_000)
    assert cup_angles(server.session.controller.goal_pose[1]).heading_rad == heading_rad


@pytest.mark.browser
def test_the_tilt_arc_tips_the_cup_and_a_drag_behind_the_robot_is_held_on_the_page(
    server: TeleopServer, page: Page
) -> None:
    open_teleop_page(page, server)
    controller = server.session.controller
    start = cup_angles(controller.goal_pose[1])
    drag_tilt_arc(page, server, TILT_RAD)
    # The drag's updates arrive one by one, later on a loaded machine: wait for the tip.
    wait_for(
        lambda: cup_angles(controller.goal_pose[1]).pitch_rad - start.pitch_rad > 0.5 * TILT_RAD,
        "the tilt arc to tip the cup",
    )
    wait_for(lambda: arm_still(server), "the arm to reach the tilt")
    tilted = cup_angles(controller.goal_pose[1])
    assert 0.5 * TILT_RAD < tilted.pitch_rad - start.pitch_rad < 1.5 * TILT_RAD
    assert abs(tilted.heading_rad - start.heading_rad) < 0.02  # the tilt alone

    drag_move_arrow(page, server, 1, BEHIND_THE_ROBOT_M)
    page.get_by_text("Held at the nearest reachable pose").wait_for(timeout=30_000)
    assert controller.hold_reason is not None


@pytest.mark.browser
def test_a_drag_off_the_handles_leaves_a_locked_view_still(
    server: TeleopServer, page: Page
) -> None:
    open_teleop_page(page, server)
    assert page.get_by_role("checkbox", name="Lock view").is_checked()
    camera = next(iter(server.server.get_clients().values())).camera
    before_m = camera.position.copy()
    page.mouse.move(100, 500)  # empty table, far from the handles
    page.mouse.down()
    for x_px, y_px in ((180, 460), (260, 420), (340, 380)):
        page.mouse.move(x_px, y_px)
    page.mouse.up()
    page.wait_for_timeout(1_500)
    assert np.linalg.norm(camera.position - before_m) < 1e-3

    page.get_by_text("Lock view").click()  # unlocked, the same drag orbits the camera
    wait_for(lambda: not server.gui.teach.lock_view.value, "the view to unlock")
    page.mouse.move(100, 500)
    page.mouse.down()
    for x_px, y_px in ((180, 460), (260, 420), (340, 380)):
        page.mouse.move(x_px, y_px)
    page.mouse.up()
    wait_for(lambda: np.linalg.norm(camera.position - before_m) > 0.05, "the camera to orbit")
