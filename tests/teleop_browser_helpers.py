"""Driving the teleop page in headless Debian chromium: launch it, find and drag the gizmo.

Shared by the browser test and the drag-latency benchmark.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from playwright.sync_api import Page

from collector.teleop.limits import quat_to_rotation
from collector.teleop.server import TeleopServer
from tests.chromium import chromium_context


def wait_for(condition: Callable[[], object], what: str, timeout_s: float = 30.0) -> None:
    deadline_s = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline_s:
            raise AssertionError(f"timed out after {timeout_s:.0f} s waiting for {what}")
        time.sleep(0.1)


def open_teleop_page(page: Page, server: TeleopServer) -> None:
    """Load the page; wait until its camera reached the server and its controls are drawn."""
    page.goto(server.url)
    wait_for(lambda: server.server.get_clients(), "the page to connect")
    client = next(iter(server.server.get_clients().values()))
    wait_for(lambda: client.camera.image_width > 0, "the page's camera")
    page.get_by_role("button", name="Start recording [R]").wait_for(timeout=60_000)


@contextmanager
def chromium_page(viewport: dict[str, int]) -> Iterator[Page]:
    """A page of a fresh headless chromium profile (`tests.chromium`: flags for SwiftShader)."""
    with (
        tempfile.TemporaryDirectory() as profile,
        chromium_context(Path(profile), viewport) as context,
    ):
        yield context.new_page()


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
    """Press on the gizmo's x arrow and drag it `distance_m` along that axis, in 4 moves."""
    pos_m, rot = server.session.controller.goal_pose
    grab_m = pos_m + 0.75 * server.config.gizmo_scale_m * rot[:, 0]
    start = np.array(screen_point(server, grab_m))
    end = np.array(screen_point(server, grab_m + distance_m * rot[:, 0]))
    page.mouse.move(*start)
    page.mouse.down()
    for fraction in (0.25, 0.5, 0.75, 1.0):
        page.mouse.move(*(start + (end - start) * fraction))
    page.mouse.up()
