"""Queued jog steps on real MuJoCo physics and a real (browserless) teleop server: the arm
goes through them in order at the jog speed without stopping, and runs at most
`MAX_JOG_LEAD_S` behind the keys."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from collector.teleop.controller import TeleopController
from collector.teleop.jog import (
    DEFAULT_JOG_SPEED,
    DEFAULT_JOG_STEP,
    JOG_SPEEDS,
    JOG_STEPS,
    MAX_JOG_LEAD_S,
    Jog,
    JogChange,
    jogged_pose,
)
from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import SessionConfig
from tests.teleop_browser_helpers import wait_for

SCENE = SceneConfig(food_pieces=10)
STEP = JOG_STEPS[2]  # 1 cm / 5°
SPEED_M_S, SPEED_RAD_S = 0.05, float(np.deg2rad(25.0))


@pytest.fixture
def controller() -> TeleopController:
    return TeleopController(SimStation(FeedingSim(build_scene(SCENE))), SpoonIK())


def queue(controller: TeleopController, jogs: list[Jog]) -> np.ndarray:
    """Queue `jogs` as presses do; the last queued position."""
    for jog in jogs:
        pos_m, rot = jogged_pose(jog, STEP, *controller.queued_pose)
        assert controller.limit_broken(pos_m, rot) is None
        controller.queue_goal_pose(pos_m, rot, SPEED_M_S, SPEED_RAD_S)
    return controller.queued_pose[0]


def command_path_m(controller: TeleopController, ticks: int) -> np.ndarray:
    path = [controller.command_pose[0]]
    for _ in range(ticks):
        controller.tick()
        path.append(controller.command_pose[0])
    return np.array(path)


def test_queued_steps_run_in_order_at_the_jog_speed_without_stopping(
    controller: TeleopController,
) -> None:
    start_m = controller.command_pose[0]
    jogs = [Jog.AWAY] * 3 + [Jog.DOWN] * 2
    end_m = queue(controller, jogs)
    assert controller.queued_steps == len(jogs) - 1  # the first is the goal at once
    assert controller.queued_s == pytest.approx(len(jogs) * STEP.length_m / SPEED_M_S)
    dt_s = 1.0 / controller.station.control_hz
    ticks = round(len(jogs) * STEP.length_m / SPEED_M_S / dt_s)
    path = command_path_m(controller, ticks + 5)
    moved_m = np.linalg.norm(np.diff(path, axis=0), axis=1)
    # Every tick moves the command at the jog speed but the last: a step's remainder and
    # the next one's start share a tick, so no tick between the steps stands still.
    assert moved_m[: ticks - 1] == pytest.approx(SPEED_M_S * dt_s, rel=1e-6)
    np.testing.assert_allclose(path[ticks], end_m, atol=1e-9)
    assert moved_m[ticks + 1 :].max() < 1e-12
    # In order: the drop starts only after the moves away are done (no corner cut).
    going_away = path[:, 1] < start_m[1] + 3 * STEP.length_m - 1e-9
    assert np.all(np.abs(path[going_away, 2] - start_m[2]) < 1e-9)
    assert controller.queued_steps == 0 and controller.queued_s == pytest.approx(0.0, abs=1e-9)


def test_turns_queue_at_the_angular_jog_speed(controller: TeleopController) -> None:
    queue(controller, [Jog.TIP_DOWN, Jog.TIP_DOWN])
    assert controller.queued_s == pytest.approx(2 * STEP.angle_rad / SPEED_RAD_S, rel=1e-6)
    assert DEFAULT_JOG_SPEED.duration_s(Jog.TIP_DOWN, STEP) == pytest.approx(
        STEP.angle_rad / DEFAULT_JOG_SPEED.angular_speed_rad_s
    )


def test_a_handle_goal_drops_the_queue(controller: TeleopController) -> None:
    queue(controller, [Jog.LEFT] * 4)
    pos_m, rot = controller.command_pose
    controller.set_goal_pose(pos_m + np.array([0.0, 0.0, 0.02]), rot)
    assert controller.queued_steps == 0
    np.testing.assert_allclose(controller.queued_pose[0], controller.goal_pose[0])


def test_limits_are_checked_from_where_the_queue_ends(controller: TeleopController) -> None:
    limits = controller.limits
    pos_m, rot = controller.goal_pose
    presses = int((pos_m[2] - limits.min_height_m) // STEP.length_m)
    queue(controller, [Jog.DOWN] * presses)
    below_m, _ = jogged_pose(Jog.DOWN, STEP, *controller.queued_pose)
    # The goal is still high above the table; the step after the queue is not.
    assert controller.goal_pose[0][2] > limits.min_height_m + 0.05
    assert controller.limit_broken(below_m, rot) == "below the table top"


def test_presses_past_the_lead_are_refused_on_the_page(tmp_path: Path) -> None:
    config = TeleopServerConfig(session=SessionConfig(folder=tmp_path), scene=SCENE, port=0)
    server = TeleopServer(config)
    server.start()
    try:
        notice = server.gui.teach.notice
        for jog in (Jog.RIGHT, Jog.LEFT, Jog.RIGHT):
            server.request(jog)
        wait_for(lambda: "Jogging: " in notice.content, "the queue on the page")
        controller = server.session.controller
        wait_for(lambda: controller.queued_steps == 0, "the arm to go through the queue")
        wait_for(lambda: notice.content == "", "the notice to clear")
        step_s = DEFAULT_JOG_SPEED.duration_s(Jog.RIGHT, server.gui.teach.step)
        presses = int(MAX_JOG_LEAD_S / step_s) + 4
        for jog in [Jog.RIGHT, Jog.LEFT] * (presses // 2):
            server.request(jog)
        wait_for(lambda: "behind the keys" in notice.content, "the refusal on the page")
        assert controller.queued_s <= MAX_JOG_LEAD_S + step_s
        wait_for(lambda: controller.queued_steps == 0, "the arm to go through the queue")
    finally:
        server.close()


def test_the_step_and_speed_keys_move_the_dropdowns_one_notch_and_the_next_press_uses_them(
    tmp_path: Path,
) -> None:
    config = TeleopServerConfig(session=SessionConfig(folder=tmp_path), scene=SCENE, port=0)
    server = TeleopServer(config)
    server.start()
    try:
        teach, controller = server.gui.teach, server.session.controller
        faster = JOG_SPEEDS[JOG_SPEEDS.index(DEFAULT_JOG_SPEED) + 1]
        server.request(JogChange.FASTER)
        wait_for(lambda: teach.jog_speed.value == faster.label, "the faster jog speed")
        larger = JOG_STEPS[JOG_STEPS.index(DEFAULT_JOG_STEP) + 1]
        server.request(JogChange.LARGER_STEP)
        wait_for(lambda: teach.step == larger, "the larger jog step")
        for _ in range(3):
            server.request(Jog.RIGHT)
        wait_for(lambda: controller.queued_steps == 2, "two steps queued after the first")
        # Two whole steps and what is left of the first, at the new step and speed (at the
        # default speed it would be twice as long).
        step_s = faster.duration_s(Jog.RIGHT, larger)
        assert step_s < controller.queued_s <= 3 * step_s + 1e-9
        for _ in JOG_SPEEDS:  # past the fastest: refused on the page, the speed kept
            server.request(JogChange.FASTER)
        wait_for(lambda: "Key refused (faster jog speed)" in teach.notice.content, "the refusal")
        assert teach.speed == JOG_SPEEDS[-1]
        for _ in JOG_STEPS:
            server.request(JogChange.SMALLER_STEP)
        wait_for(lambda: "the smallest" in teach.notice.content, "the refusal at the end")
        assert teach.step == JOG_STEPS[0]
    finally:
        server.close()
