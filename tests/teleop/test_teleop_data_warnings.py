"""The data warnings on real MuJoCo states of the default scene, and as an episode's log."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from collector.sim.feeding_sim import FeedingSim
from collector.sim.render import SceneCamera, pose_at
from collector.sim.scene import Scene, build_scene
from collector.sim.scene_config import SceneConfig
from collector.teleop.data_warnings import (
    DataWarningLog,
    StateCheck,
    StateChecker,
    WarningKind,
    WarningThresholds,
    long_episode,
)

WRIST_IN_FRONT_OF_THE_BOWL_RAD = (-1.75, -0.8, 1.2, -1.5, -1.5708, 0.0)  # seen from the camera
FINE = StateCheck(0.0, 1.5, "elbow_joint", 0.4)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return build_scene(SceneConfig(food_pieces=30))


@pytest.fixture(scope="module")
def settled(scene: Scene) -> mujoco.MjData:
    sim = FeedingSim(scene)
    sim.reset()
    return sim.data


def posed(scene: Scene, settled: mujoco.MjData, joints_rad: tuple[float, ...]) -> mujoco.MjData:
    data = mujoco.MjData(scene.model)
    qpos = settled.qpos.copy()
    qpos[scene.joint_qpos_adr] = joints_rad
    pose_at(scene.model, data, qpos)
    return data


def test_the_start_pose_warns_of_nothing(scene: Scene, settled: mujoco.MjData) -> None:
    check = StateChecker(scene).check(settled)
    limits = WarningThresholds()
    assert check.bowl_hidden_share == 0.0
    assert check.joint_limit_margin_rad > limits.joint_limit_margin_rad
    assert check.min_singular_value > 4 * limits.min_singular_value


def test_the_bowl_behind_the_wrist_is_hidden_as_the_render_shows(
    scene: Scene, settled: mujoco.MjData
) -> None:
    data = posed(scene, settled, WRIST_IN_FRONT_OF_THE_BOWL_RAD)
    share = StateChecker(scene).bowl_hidden_share(data)
    bowl_geoms = np.flatnonzero(scene.model.geom_bodyid == scene.bowl_body_id)
    with SceneCamera(scene) as camera:
        seen_px = np.isin(camera.render_geom_ids(data), bowl_geoms).sum()
        unhidden_px = np.isin(camera.render_geom_ids(settled), bowl_geoms).sum()
    rendered_share = 1.0 - seen_px / unhidden_px
    assert share > WarningThresholds().bowl_hidden_share
    assert share == pytest.approx(rendered_share, abs=0.15)


def test_a_straight_wrist_is_singular_and_a_folded_elbow_at_its_limit(
    scene: Scene, settled: mujoco.MjData
) -> None:
    checker, limits = StateChecker(scene), WarningThresholds()
    start = settled.qpos[scene.joint_qpos_adr]
    wrist_straight = start.copy()
    wrist_straight[4] = 0.02  # wrist 2: wrist 1 and wrist 3 nearly in line
    assert checker.check(posed(scene, settled, tuple(wrist_straight))).min_singular_value < (
        limits.min_singular_value
    )
    folded = start.copy()
    folded[2] = np.pi - 0.02  # the elbow 0.02 rad before its end
    check = checker.check(posed(scene, settled, tuple(folded)))
    assert check.nearest_limit_joint == "elbow_joint"
    assert check.joint_limit_margin_rad == pytest.approx(0.02, abs=1e-3)


def test_the_log_warns_of_a_hidden_bowl_only_after_a_moment() -> None:
    limits = WarningThresholds(bowl_hidden_s=0.5)
    hidden = StateCheck(0.8, 1.5, "elbow_joint", 0.4)
    log = DataWarningLog(limits)
    for step in range(30):  # 3 s at 10 Hz: hidden 0.3 s, then 0.9 s
        time_s = step / 10
        log.add(time_s, hidden if 5 <= step < 8 or 15 <= step < 24 else FINE)
        if step == 22:  # hidden since 1.5 s
            assert [warning.kind for warning in log.active()] == [WarningKind.BOWL_HIDDEN]
    assert log.active() == []
    [warning] = log.warnings()
    assert (warning.kind, warning.start_s, warning.end_s) == (WarningKind.BOWL_HIDDEN, 1.5, 2.4)
    assert "80% of it out of sight" in warning.describe()


def test_the_log_warns_of_every_moment_at_a_limit_or_singularity() -> None:
    log = DataWarningLog(WarningThresholds())
    log.add(0.0, FINE)
    log.add(0.1, StateCheck(0.0, 0.01, "elbow_joint", 0.01))
    log.add(0.2, FINE)
    kinds = [warning.kind for warning in log.warnings()]
    assert kinds == [WarningKind.JOINT_LIMIT, WarningKind.SINGULARITY]
    assert "elbow_joint 0.6° from its limit" in log.warnings()[0].detail


def test_an_episode_far_longer_than_a_scoop_warns() -> None:
    limits = WarningThresholds(long_episode_s=60.0)
    assert long_episode(59.0, limits) is None
    warning = long_episode(201.0, limits)
    assert warning is not None and warning.detail == "201 s, over 60 s"
