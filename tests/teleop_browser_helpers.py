"""Driving the teleop page in headless Debian chromium: launch it, find and drag the handles.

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

from collector.page_operator.chromium import chromium_context
from collector.sim.scene_config import SceneConfig
from collector.teleop.handles import Handle, ring_base_rotation
from collector.teleop.limits import quat_to_rotation
from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import SessionConfig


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
def running_teleop_server(folder: Path) -> Iterator[TeleopServer]:
    """A started teleop server recording into `folder`, on a free loopback port, over the
    default scene with 30 food pieces (a light scene for browser tests); closed after."""
    config = TeleopServerConfig(
        session=SessionConfig(folder=folder, operator="browser-test"),
        scene=SceneConfig(food_pieces=30),
        port=0,
    )
    teleop = TeleopServer(config)
    teleop.start()
    try:
        yield teleop
    finally:
        teleop.close()


@contextmanager
def chromium_page(viewport: dict[str, int]) -> Iterator[Page]:
    """A page of a fresh headless chromium profile (`collector.page_operator.chromium`: its
    flags, WebGL drawn by Mesa's llvmpipe or SwiftShader)."""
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


def handle_length_m(server: TeleopServer, point_m: np.ndarray) -> float:
    """How long the page draws the handles (`size_px` on screen) at `point_m`: drei's fixed-size
    `PivotControls` scale to that many pixels at the handle's depth."""
    camera = next(iter(server.server.get_clients().values())).camera
    depth_m = float((quat_to_rotation(camera.wxyz).T @ (point_m - camera.position))[2])
    focal_px = camera.image_height / 2 / np.tan(camera.fov / 2)
    return server.config.handles.size_px * depth_m / focal_px


def drag_screen_path(page: Page, points_px: list[np.ndarray]) -> None:
    """Press at the first point, move through the others, release at the last."""
    page.mouse.move(*points_px[0])
    page.mouse.down()
    for point in points_px[1:]:
        page.mouse.move(*point)
    page.mouse.up()


def drag_move_arrow(page: Page, server: TeleopServer, axis: int, distance_m: float) -> None:
    """Press on a move arrow (0, 1, 2: red +x, green +y, blue +z, at the handle point above
    the cup) and drag it `distance_m` along that table axis, in 4 moves."""
    pos_m, _ = server.session.controller.goal_pose
    anchor_m = pos_m + np.asarray(server.config.handles.offset_m)
    direction = np.eye(3)[axis]
    grab_m = anchor_m + 0.6 * handle_length_m(server, anchor_m) * direction
    start = np.array(screen_point(server, grab_m))
    end = np.array(screen_point(server, grab_m + distance_m * direction))
    drag_screen_path(page, [start + (end - start) * f for f in (0.0, 0.25, 0.5, 0.75, 1.0)])


def drag_tilt_arc(page: Page, server: TeleopServer, tip_down_rad: float) -> None:
    """Press on the tilt arc around the cup at its middle and turn it by `tip_down_rad`
    (positive: tip down), in 4 moves along the arc."""
    pos_m, rot = server.session.controller.goal_pose
    base = ring_base_rotation(Handle.TILT, rot)  # its x axis is minus the lateral axis
    radius_m = 0.65 * handle_length_m(server, pos_m)
    angles = np.pi / 4 + tip_down_rad * np.linspace(0.0, 1.0, 5)
    points = [pos_m + radius_m * (np.cos(a) * base[:, 1] + np.sin(a) * base[:, 2]) for a in angles]
    drag_screen_path(page, [np.array(screen_point(server, point)) for point in points])
