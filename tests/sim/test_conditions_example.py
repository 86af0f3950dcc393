"""docs/conditions-example.toml loads, and every entry in it builds a real scene."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from collector.sim.condition_file import load_conditions
from collector.sim.conditions import PAPER_CONDITIONS
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from tests.conditions_helpers import EXAMPLE_CONDITIONS_FILE

DOCUMENT = tomllib.loads(EXAMPLE_CONDITIONS_FILE.read_text())
CONDITIONS = load_conditions(EXAMPLE_CONDITIONS_FILE)


def test_the_example_adds_a_bowl_a_food_two_positions_and_a_distractor_set() -> None:
    assert set(CONDITIONS.bowls) - set(PAPER_CONDITIONS.bowls) == set(DOCUMENT["bowls"])
    assert set(CONDITIONS.foods) - set(PAPER_CONDITIONS.foods) == set(DOCUMENT["foods"])
    added_positions = set(CONDITIONS.positions_m) - set(PAPER_CONDITIONS.positions_m)
    assert added_positions == set(DOCUMENT["positions"]) and len(added_positions) == 2
    added_sets = set(CONDITIONS.distractor_sets) - set(PAPER_CONDITIONS.distractor_sets)
    assert added_sets == set(DOCUMENT["distractor_sets"])


@pytest.mark.parametrize("bowl", list(DOCUMENT["bowls"]))
def test_each_example_bowl_builds_to_its_size(bowl: str) -> None:
    scene = build_scene(SceneConfig(bowl=bowl, conditions=CONDITIONS))
    assert scene.bowl.top_radius_m == DOCUMENT["bowls"][bowl]["top_diameter_m"] / 2
    assert scene.food_count > 0


@pytest.mark.parametrize("food", list(DOCUMENT["foods"]))
def test_each_example_food_fills_a_bowl(food: str) -> None:
    base = build_scene(SceneConfig(food=DOCUMENT["foods"][food]["base"], conditions=CONDITIONS))
    scene = build_scene(SceneConfig(food=food, conditions=CONDITIONS))
    assert 0 < scene.food_count < base.food_count  # the example's fill is the thinner one


@pytest.mark.parametrize("position", list(DOCUMENT["positions"]))
def test_each_example_position_places_the_bowl_there(position: str) -> None:
    scene = build_scene(SceneConfig(position=position, jitter_m=0.0, conditions=CONDITIONS))
    np.testing.assert_allclose(scene.bowl_xy_m, DOCUMENT["positions"][position])


@pytest.mark.parametrize("distractor_set", list(DOCUMENT["distractor_sets"]))
def test_each_example_distractor_set_places_its_props(distractor_set: str) -> None:
    config = SceneConfig(distractors=True, distractor_set=distractor_set, conditions=CONDITIONS)
    scene = build_scene(config)
    assert set(scene.distractor_xy_m) == set(DOCUMENT["distractor_sets"][distractor_set])
