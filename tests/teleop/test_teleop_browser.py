"""End to end in a real headless Chromium: drag the gizmo, record from the page, check the file.

WebGL drawn on the CPU takes up to a few hundred milliseconds a frame and every mouse event
waits for one, so the drag uses few events and every wait polls the server for its condition.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from playwright.sync_api import FloatRect, Locator, Page

from collector.recording.reader import open_recording
from collector.recording.verify import verify_recording
from collector.teleop.server import TeleopServer
from collector.teleop.session import EpisodeState
from tests.teleop_browser_helpers import (
    drag_move_arrow,
    open_teleop_page,
    wait_for,
)

ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts"
DRAG_M = 0.08  # along the red arrow: the robot's right (+x)


@pytest.mark.browser
def test_drag_and_record_from_the_page(server: TeleopServer, page: Page) -> None:
    open_teleop_page(page, server)
    assert_status_below_episode_buttons(page)

    page.keyboard.press("r")  # the shortcut
    wait_for(lambda: server.session.state is EpisodeState.RECORDING, "recording to start")
    start_goal_m = server.session.controller.goal_pose[0]
    drag_move_arrow(page, server, 0, DRAG_M)
    wait_for(lambda: server.latency.drag_count >= 3, "gizmo updates from the mouse")
    goal_m = server.session.controller.goal_pose[0]
    moved_m = goal_m - start_goal_m
    assert np.linalg.norm(moved_m) > 0.6 * DRAG_M

    def arm_arrived() -> bool:
        cup_m = server.session.controller.ik.site_pose(server.session.station.joint_positions_rad)[
            0
        ]
        return bool(np.linalg.norm(cup_m - goal_m) < 0.003)

    wait_for(arm_arrived, "the arm to reach the dragged pose")
    page.get_by_role("button", name="Stop recording [R]").click(timeout=60_000)  # the button
    wait_for(lambda: server.session.state is EpisodeState.REVIEW, "recording to stop")
    page.keyboard.press("k")  # the shortcut
    wait_for(lambda: server.session.last_saved is not None, "the episode to be saved")
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "teleop_page.png"))

    path = server.session.last_saved
    assert path is not None and path.parent == server.config.session.folder
    report = verify_recording(path)
    assert report.ok, report.problems
    with open_recording(path) as recording:
        # At least the frames of the motion: the goal moves no faster than the speed limit.
        travel_s = np.linalg.norm(moved_m) / server.session.controller.limits.max_speed_m_s
        assert len(recording) >= travel_s * recording.camera_hz
        tip_start_m = np.array(recording.tip_pose(0).position_m)
        tip_end_m = np.array(recording.tip_pose(len(recording) - 1).position_m)
        joints_moved_rad = np.abs(recording.joints(len(recording) - 1) - recording.joints(0))
        assert recording.metadata.info.operator == "browser-test"
    # The spoon tip moved as the gizmo was dragged (the tip is rigidly offset from the cup
    # centre and the drag only translates), and the arm's joints moved to carry it.
    np.testing.assert_allclose(tip_end_m - tip_start_m, moved_m, atol=0.006)
    assert joints_moved_rad.max() > 0.05


def assert_status_below_episode_buttons(page: Page) -> None:
    """The status gains a line when the simulation falls behind real time or a message
    comes; below the episode buttons it cannot move them under the pointer (it did, above
    them: a click meant for Stop recording met Discard)."""
    names = re.compile(r"^(Start recording|Save|Discard|Re-record) \[")
    buttons = page.get_by_role("button", name=names)
    assert buttons.count() == 4
    status = page.get_by_text("Episode:", exact=True)
    button_bottom_px = max(box["y"] + box["height"] for box in map(bounding_box, buttons.all()))
    assert bounding_box(status)["y"] >= button_bottom_px


def bounding_box(locator: Locator) -> FloatRect:
    box = locator.bounding_box()
    assert box is not None, f"{locator} is not on the page"
    return box
