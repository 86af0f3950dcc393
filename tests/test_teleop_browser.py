"""End to end in a real headless Chromium: drag the gizmo, record from the page, check the file.

SwiftShader WebGL draws a frame every few hundred milliseconds and every mouse event waits
for one, so the drag uses few events and every wait polls the server for its condition.
"""

from __future__ import annotations

import shutil
import socket
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from playwright.sync_api import Page, sync_playwright

from collector.recording_reader import open_recording
from collector.recording_verify import verify_recording
from collector.scene_config import SceneConfig
from collector.teleop_limits import quat_to_rotation
from collector.teleop_server import TeleopServer, TeleopServerConfig
from collector.teleop_session import EpisodeState, SessionConfig

ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 1000, "height": 640}
DRAG_M = 0.08  # along the gizmo's x arrow


def wait_for(condition: Callable[[], object], what: str, timeout_s: float = 30.0) -> None:
    deadline_s = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline_s:
            raise AssertionError(f"timed out after {timeout_s:.0f} s waiting for {what}")
        time.sleep(0.1)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture
def server(tmp_path: Path) -> Iterator[TeleopServer]:
    config = TeleopServerConfig(
        session=SessionConfig(folder=tmp_path, operator="browser-test"),
        scene=SceneConfig(food_pieces=30),
        port=free_port(),
    )
    teleop = TeleopServer(config)
    teleop.start()
    yield teleop
    teleop.close()


@pytest.fixture
def page(server: TeleopServer, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Page]:
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.fail("the Debian chromium package is needed (apt-get install chromium)")
    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=chromium,
            args=CHROMIUM_ARGS,
            headless=True,
            viewport=VIEWPORT,
        )
        try:
            yield context.new_page()
        finally:
            context.close()


def screen_point(server: TeleopServer, world_m: np.ndarray) -> tuple[float, float]:
    """Where a world point appears on the page, through the client's own camera (viser's
    camera frame is OpenCV's: x right, y down, z forward)."""
    camera = next(iter(server.server.get_clients().values())).camera
    in_camera = quat_to_rotation(camera.wxyz).T @ (world_m - camera.position)
    focal_px = camera.image_height / 2 / np.tan(camera.fov / 2)
    return (
        camera.image_width / 2 + focal_px * in_camera[0] / in_camera[2],
        camera.image_height / 2 + focal_px * in_camera[1] / in_camera[2],
    )


def drag_gizmo_x_arrow(page: Page, server: TeleopServer, distance_m: float) -> None:
    pos_m, rot = server.session.controller.goal_pose
    grab_m = pos_m + 0.75 * server.config.gizmo_scale_m * rot[:, 0]
    start = np.array(screen_point(server, grab_m))
    end = np.array(screen_point(server, grab_m + distance_m * rot[:, 0]))
    page.mouse.move(*start)
    page.mouse.down()
    for fraction in (0.25, 0.5, 0.75, 1.0):
        page.mouse.move(*(start + (end - start) * fraction))
    page.mouse.up()


@pytest.mark.browser
def test_drag_and_record_from_the_page(server: TeleopServer, page: Page) -> None:
    page.goto(server.url)
    wait_for(lambda: server.server.get_clients(), "the page to connect")
    client = next(iter(server.server.get_clients().values()))
    wait_for(lambda: client.camera.image_width > 0, "the page's camera")
    page.get_by_role("button", name="Start recording [R]").wait_for(timeout=30_000)

    page.keyboard.press("r")  # the shortcut
    wait_for(lambda: server.session.state is EpisodeState.RECORDING, "recording to start")
    start_goal_m = server.session.controller.goal_pose[0]
    drag_gizmo_x_arrow(page, server, DRAG_M)
    wait_for(lambda: server.latency.drag_count >= 3, "gizmo updates from the mouse")
    goal_m = server.session.controller.goal_pose[0]
    moved_m = goal_m - start_goal_m
    assert np.linalg.norm(moved_m) > 0.6 * DRAG_M

    def arm_arrived() -> bool:
        cup_m = server.session.controller.ik.site_pose(server.session.sim.joint_positions_rad)[0]
        return bool(np.linalg.norm(cup_m - goal_m) < 0.003)

    wait_for(arm_arrived, "the arm to reach the dragged pose")
    page.get_by_role("button", name="Stop recording [R]").click()  # the button
    wait_for(lambda: server.session.state is EpisodeState.REVIEW, "recording to stop")
    page.keyboard.press("s")
    wait_for(lambda: server.session.last_saved is not None, "the episode to be saved")
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "teleop_page.png"))

    path = server.session.last_saved
    assert path is not None and path.parent == server.config.session.folder
    report = verify_recording(path)
    assert report.ok, report.problems
    with open_recording(path) as recording:
        assert len(recording) >= 30
        tip_start_m = np.array(recording.tip_pose(0).position_m)
        tip_end_m = np.array(recording.tip_pose(len(recording) - 1).position_m)
        joints_moved_rad = np.abs(recording.joints(len(recording) - 1) - recording.joints(0))
        assert recording.metadata.info.operator == "browser-test"
    # The spoon tip moved as the gizmo was dragged (the tip is rigidly offset from the cup
    # centre and the drag only translates), and the arm's joints moved to carry it.
    np.testing.assert_allclose(tip_end_m - tip_start_m, moved_m, atol=0.006)
    assert joints_moved_rad.max() > 0.05
