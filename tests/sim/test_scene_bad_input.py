"""Unknown names and a robot file without the UR5e joints fail with one line naming the valid."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from collector.sim.robot import packaged_ur5e_mjcf
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig


@pytest.mark.parametrize(
    ("field", "value", "valid"),
    [
        ("bowl", "XL", "TG, PS, PM, PL"),
        ("food", "soup", "granular, liquid, semi-solid"),
        ("position", "P4", "P1, P2, P3"),
    ],
)
def test_unknown_condition_names_list_the_valid_ones(field: str, value: str, valid: str) -> None:
    with pytest.raises(ValueError, match=f"unknown {field} '{value}'; valid: {valid}") as error:
        SceneConfig(**{field: value})
    assert "\n" not in str(error.value)


def test_mjcf_without_ur5e_joints_is_refused(tmp_path: Path) -> None:
    mjcf = tmp_path / "arm.xml"
    mjcf.write_text(
        "<mujoco><worldbody><body name='base'><joint name='shoulder_pan_joint'/>"
        "<geom size='0.1'/></body></worldbody></mujoco>"
    )
    with pytest.raises(ValueError) as error:
        build_scene(SceneConfig(robot_mjcf=mjcf))
    message = str(error.value)
    assert "\n" not in message
    assert str(mjcf) in message
    assert "missing joints shoulder_lift_joint, elbow_joint" in message
    assert "a UR5e has shoulder_pan_joint, shoulder_lift_joint" in message


@pytest.mark.parametrize("content", [None, "<mujoco><worldbody>"])
def test_missing_or_broken_mjcf_is_one_line(tmp_path: Path, content: str | None) -> None:
    mjcf = tmp_path / "robot.xml"
    if content is not None:
        mjcf.write_text(content)
    with pytest.raises(ValueError) as error:
        build_scene(SceneConfig(robot_mjcf=mjcf))
    assert str(mjcf) in str(error.value)
    assert "\n" not in str(error.value)


def test_a_users_own_ur5e_folder_builds_from_anywhere(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    user_folder = tmp_path / "my_robots" / "ur5e"
    shutil.copytree(packaged_ur5e_mjcf().parent, user_folder)
    monkeypatch.chdir(tmp_path)
    scene = build_scene(SceneConfig(robot_mjcf=user_folder / "ur5e.xml", food_pieces=3))
    assert scene.food_count == 3
    assert scene.model.nu == 6
    assert scene.model.nmesh > 20


def test_scene_config_round_trips_through_a_dict() -> None:
    config = SceneConfig(bowl="PL", food="liquid", position="P3", distractors=True, seed=9)
    assert SceneConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ValueError, match="unknown scene config keys: colour"):
        SceneConfig.from_dict({**config.to_dict(), "colour": "red"})
