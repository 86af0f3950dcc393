"""The contact sheet renders every condition into one PNG grid, a lab's own too."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from collector.sim.bowl_box import bowl_box_px
from collector.sim.condition_file import load_conditions
from collector.sim.contact_sheet_cli import main
from collector.sim.scene import build_scene
from collector.sim.scene_config import CameraConfig, SceneConfig
from tests.conditions_helpers import EXAMPLE_CONDITIONS_FILE

LABEL_PX = 22


def test_contact_sheet_has_a_tile_per_condition(tmp_path: Path) -> None:
    output = tmp_path / "sheet.png"
    exit_code = main(
        ["--output", str(output), "--width-px", "96", "--height-px", "72", "--settle-s", "0"]
    )
    assert exit_code == 0
    sheet = cv2.imread(str(output))
    tile_height = 72 + LABEL_PX
    assert sheet.shape == (5 * tile_height, 9 * 96, 3)
    for row in range(5):
        for column in range(9 if row < 4 else 1):
            top, left = row * tile_height + LABEL_PX, column * 96
            tile = sheet[top : (row + 1) * tile_height, left : left + 96]
            assert tile.std() > 10, f"tile {row},{column} is blank"
    blank_slot = sheet[4 * tile_height :, 96 * 2 :]
    assert blank_slot.min() == 255


def test_a_lab_bowl_is_drawn_where_the_bowl_stands_and_only_there(tmp_path: Path) -> None:
    output = tmp_path / "sheet.png"
    size = ["--width-px", "160", "--height-px", "120", "--settle-s", "0"]
    picks = ["--bowl", "soup_bowl", "--bowl", "TG", "--food", "granular"]
    picks += ["--position", "near_left", "--distractor-set", "breakfast"]
    conditions = ["--conditions", str(EXAMPLE_CONDITIONS_FILE)]
    assert main(["--output", str(output), *size, *conditions, *picks]) == 0

    sheet = cv2.imread(str(output))[:, :, ::-1].astype(int)
    tile_height = 120 + LABEL_PX
    assert sheet.shape == (3 * tile_height, 160, 3)  # soup_bowl, TG, then the breakfast props
    lab_bowl, glass_bowl, with_props = (
        sheet[row * tile_height + LABEL_PX : (row + 1) * tile_height] for row in range(3)
    )
    scene = build_scene(
        SceneConfig(
            bowl="soup_bowl",
            position="near_left",
            camera=CameraConfig(width_px=160, height_px=120),
            conditions=load_conditions(EXAMPLE_CONDITIONS_FILE),
        )
    )
    box = bowl_box_px(scene)  # the larger of the two bowls, at the same jittered spot
    in_box = np.zeros((120, 160), dtype=bool)
    in_box[int(box.y_min) : int(np.ceil(box.y_max)), int(box.x_min) : int(np.ceil(box.x_max))] = 1
    bowl_change = np.abs(lab_bowl - glass_bowl).sum(axis=2)
    assert bowl_change[in_box].mean() > 40 and bowl_change[~in_box].mean() < 1
    props_change = np.abs(with_props - lab_bowl).sum(axis=2)
    assert props_change[~in_box].mean() > 1  # the breakfast set's apple and jar


@pytest.mark.parametrize(
    ("options", "complaint"),
    [
        (["--bowl", "soup"], "unknown bowl 'soup'; valid: TG, PS, PM, PL, soup_bowl"),
        (["--food", "soup"], "unknown food 'soup'; valid: granular, liquid, semi-solid, shallow"),
        (["--distractor-set", "cutlery"], "unknown distractor set 'cutlery'; valid: paper, brea"),
    ],
)
def test_a_name_outside_the_file_is_one_line_listing_the_valid_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture, options: list[str], complaint: str
) -> None:
    output = tmp_path / "sheet.png"
    conditions = ["--conditions", str(EXAMPLE_CONDITIONS_FILE)]
    assert main(["--output", str(output), *conditions, *options]) == 2
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0 and complaint in error
    assert not output.exists()


def test_a_bad_conditions_file_is_one_line_naming_file_and_field(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    bad = tmp_path / "lab.toml"
    bad.write_text(EXAMPLE_CONDITIONS_FILE.read_text().replace('"apple"', '"banana"'))
    assert main(["--output", str(tmp_path / "sheet.png"), "--conditions", str(bad)]) == 2
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0
    assert f"{bad}: distractor_sets.breakfast: unknown prop 'banana'" in error
