"""Conditions from a TOML file: a lab's bowl, food, position and props build a real scene,
travel in its metadata, and every mistake is one line naming the file and the field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from collector.sim.bowl import rim_height_m
from collector.sim.condition_file import load_conditions
from collector.sim.conditions import PAPER_CONDITIONS
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig

LAB_FILE = """
[bowls.soup]
top_diameter_m = 0.16
floor_diameter_m = 0.10
depth_m = 0.05
wall_m = 0.003
rgba = [0.9, 0.3, 0.2]

[foods.thin_cereal]
base = "granular"
fill_depth_m = 0.012

[positions]
near_left = [-0.20, 0.45]

[distractor_sets]
fruit = ["apple"]
"""


def _lab_file(tmp_path: Path, text: str = LAB_FILE) -> Path:
    path = tmp_path / "lab.toml"
    path.write_text(text)
    return path


def test_a_lab_file_adds_its_entries_to_the_papers(tmp_path: Path) -> None:
    conditions = load_conditions(_lab_file(tmp_path))
    assert set(conditions.bowls) == {*PAPER_CONDITIONS.bowls, "soup"}
    soup = conditions.bowl("soup")
    assert (soup.top_radius_m, soup.floor_radius_m) == (0.08, 0.05)
    assert soup.rgba == (0.9, 0.3, 0.2, 1.0) and not soup.transparent
    thin = conditions.food("thin_cereal")
    granular = PAPER_CONDITIONS.food("granular")
    assert thin.fill_depth_m == 0.012 and thin.piece_radius_m == granular.piece_radius_m
    assert conditions.position_m("near_left") == (-0.20, 0.45)
    assert conditions.distractor_set("fruit") == ("apple",)


def test_a_scene_of_the_lab_conditions_builds_settles_and_describes_itself(
    tmp_path: Path,
) -> None:
    conditions = load_conditions(_lab_file(tmp_path))
    config = SceneConfig(
        bowl="soup",
        food="thin_cereal",
        position="near_left",
        distractors=True,
        distractor_set="fruit",
        jitter_m=0.0,
        conditions=conditions,
    )
    scene = build_scene(config)
    np.testing.assert_allclose(scene.bowl_xy_m, (-0.20, 0.45))
    assert set(scene.distractor_xy_m) == {"apple"}
    thin_count = scene.food_count
    assert thin_count < build_scene(SceneConfig(bowl="soup", conditions=conditions)).food_count
    sim = FeedingSim(scene)  # settles the food
    pieces_m = np.stack([sim.data.qpos[scene.food_qpos_adr + axis] for axis in range(3)], 1)
    assert np.all(pieces_m[:, 2] < rim_height_m(scene.bowl))  # the food lies in the lab's bowl
    from_centre_m = np.linalg.norm(pieces_m[:, :2] - scene.bowl_xy_m, axis=1)
    assert np.all(from_centre_m < scene.bowl.top_radius_m)

    as_json = json.loads(json.dumps(config.to_dict()))
    assert set(as_json["conditions"]["bowls"]) == {"soup"}  # only the entries it uses
    assert as_json["conditions"]["positions_m"] == {"near_left": [-0.20, 0.45]}
    assert SceneConfig.from_dict(as_json) == config


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("depth_m = 0.05", "depth_m = -0.01"), "bowls.soup.depth_m: must be a number in [0.02"),
        (("wall_m = 0.003", "wal_m = 0.003"), "bowls.soup: unknown key 'wal_m'"),
        (("top_diameter_m = 0.16", "top_diameter_m = 0.5"), "bowls.soup.top_diameter_m"),
        (
            ("floor_diameter_m = 0.10", "floor_diameter_m = 0.20"),
            "bowls.soup.floor_diameter_m: must be a number in [0.02, 0.16]",
        ),
        (("rgba = [0.9, 0.3, 0.2]", "rgba = [2, 0, 0]"), "bowls.soup.rgba: must be [r, g, b]"),
        (("[-0.20, 0.45]", "[-0.20, 1.20]"), "positions.near_left: (-0.2, 1.2) m is out of reach"),
        (("[-0.20, 0.45]", "[0.0, 0.1]"), "positions.near_left: (0, 0.1) m is out of reach"),
        (("[-0.20, 0.45]", '"P1"'), "positions.near_left: must be [x, y] in metres"),
        (('base = "granular"', 'base = "soup"'), "foods.thin_cereal.base: must be one of"),
        (('["apple"]', '["banana"]'), "distractor_sets.fruit: unknown prop 'banana'"),
        (("[positions]", "[position]"), "unknown key 'position'"),
        (("depth_m = 0.05", "depth_m = "), "not valid TOML"),
        (("[bowls.soup]", '[bowls."soup/bowl"]'), "bowls.'soup/bowl': a name may hold only"),
    ],
)
def test_a_mistake_is_one_line_naming_the_file_and_field(
    tmp_path: Path, change: tuple[str, str], message: str
) -> None:
    path = _lab_file(tmp_path, LAB_FILE.replace(*change))
    with pytest.raises(ValueError) as error:
        load_conditions(path)
    text = str(error.value)
    assert "\n" not in text
    assert text.startswith(str(path))
    assert message in text


def test_a_missing_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"missing\.toml: cannot read"):
        load_conditions(tmp_path / "missing.toml")


def test_a_name_outside_the_scenes_conditions_lists_the_valid_ones(tmp_path: Path) -> None:
    conditions = load_conditions(_lab_file(tmp_path))
    with pytest.raises(ValueError, match="unknown distractor set 'cutlery'; valid: paper, fruit"):
        SceneConfig(distractor_set="cutlery", conditions=conditions)
    with pytest.raises(ValueError, match="unknown bowl 'soup'"):
        SceneConfig(bowl="soup")  # the paper's set alone has no soup bowl
