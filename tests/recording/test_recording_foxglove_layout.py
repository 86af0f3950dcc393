"""The Foxglove layout shipped for recordings: its panels name only topics and fields that a
recording carries, and it ships as package data.

Foxglove's layout JSON: `configById` (panel id `Type!name` -> its config), `layout` (the split
tree of panel ids), `globalVariables`, `userNodes`, `playbackConfig`. The Image panel's
`imageMode` names the image, calibration and annotation topics; a Plot panel's `paths` are
message paths, `/topic.field...`.
"""

from __future__ import annotations

import dataclasses
import json
import re
import tomllib
from importlib import resources
from pathlib import Path

from collector.recording import contract
from collector.recording.reader import open_recording
from collector.recording.types import FoodState
from tests.recording_helpers import write_episode

REPO_ROOT = Path(__file__).resolve().parents[2]
LAYOUT_FILE = "foxglove_layout.json"
JOINT_PATH = re.compile(r'\.joints\[:\]\{name=="(?P<name>\w+)"\}\.position')


def load_layout() -> dict:
    return json.loads((resources.files("collector.recording") / LAYOUT_FILE).read_text())


def panel_ids(node: dict | str) -> list[str]:
    if isinstance(node, str):
        return [node]
    return panel_ids(node["first"]) + panel_ids(node["second"])


def plot_paths(panel: dict) -> list[str]:
    return [path["value"] for path in panel["paths"]]


def test_the_layout_shows_the_camera_with_the_bowl_box_the_joints_and_the_food_state():
    layout = load_layout()
    assert set(layout) == {"configById", "globalVariables", "userNodes", "playbackConfig", "layout"}
    panels = layout["configById"]
    assert sorted(panel_ids(layout["layout"])) == sorted(panels)
    image = next(config for panel, config in panels.items() if panel.startswith("Image!"))
    assert image["imageMode"]["imageTopic"] == contract.TOPIC_CAMERA_IMAGE
    assert image["imageMode"]["calibrationTopic"] == contract.TOPIC_CAMERA_CALIBRATION
    assert set(image["imageMode"]["annotations"]) == {contract.TOPIC_BOWL_BOX}
    plots = {
        config["title"]: plot_paths(config)
        for panel, config in panels.items()
        if panel.startswith("Plot!")
    }
    joints = plots["joint positions (rad)"]
    assert all(path.startswith(contract.TOPIC_JOINT_STATES + ".") for path in joints)
    assert [JOINT_PATH.search(path)["name"] for path in joints] == list(contract.JOINT_NAMES)
    food = plots["food state (pieces)"]
    assert food == [
        f"{contract.TOPIC_FOOD_STATE}.{field.name}" for field in dataclasses.fields(FoodState)
    ]


def test_every_topic_the_layout_names_is_one_a_recording_carries(tmp_path):
    layout = load_layout()
    topics = set()
    for panel, config in layout["configById"].items():
        if panel.startswith("Image!"):
            image_mode = config["imageMode"]
            topics |= {image_mode["imageTopic"], image_mode["calibrationTopic"]}
            topics |= set(image_mode["annotations"])
        else:
            topics |= {path.split(".", 1)[0] for path in plot_paths(config)}
    assert topics <= set(contract.SCHEMA_BY_TOPIC)
    with open_recording(write_episode(tmp_path, "simulated", range(3))) as recording:
        carried = {topic for topic, count in recording.message_counts().items() if count}
    assert topics <= carried


def test_the_layout_ships_with_the_package():
    pyproject = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())
    package_data = pyproject["tool"]["setuptools"]["package-data"]
    assert LAYOUT_FILE in package_data["collector.recording"]
