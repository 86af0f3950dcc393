"""The contact sheet renders every condition into one PNG grid."""

from __future__ import annotations

from pathlib import Path

import cv2

from collector.sim.contact_sheet_cli import main


def test_contact_sheet_has_a_tile_per_condition(tmp_path: Path) -> None:
    output = tmp_path / "sheet.png"
    exit_code = main(
        ["--output", str(output), "--width-px", "96", "--height-px", "72", "--settle-s", "0"]
    )
    assert exit_code == 0
    sheet = cv2.imread(str(output))
    tile_height = 72 + 22
    assert sheet.shape == (5 * tile_height, 9 * 96, 3)
    for row in range(5):
        for column in range(9 if row < 4 else 1):
            tile = sheet[row * tile_height + 22 : (row + 1) * tile_height, column * 96 :][:, :96]
            assert tile.std() > 10, f"tile {row},{column} is blank"
    blank_slot = sheet[4 * tile_height :, 96 * 2 :]
    assert blank_slot.min() == 255
