"""A contact sheet: the scene camera's view of every bowl × food × position in one PNG."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from collector.sim.conditions import PAPER_CONDITIONS, ConditionSet, lookup
from collector.sim.feeding_sim import SETTLE_S, FeedingSim
from collector.sim.render import SceneCamera
from collector.sim.scene import build_scene
from collector.sim.scene_config import CameraConfig, SceneConfig

_LABEL_HEIGHT_PX = 22


@dataclass(frozen=True)
class ContactSheetConfig:
    """What the sheet shows and where it goes. Empty name tuples mean every name of
    `conditions`."""

    output: Path = Path("contact_sheet.png")
    camera: CameraConfig = field(default_factory=CameraConfig)
    seed: int = 0
    settle_s: float = SETTLE_S  # let the food fall into a heap before the picture
    conditions: ConditionSet = field(default_factory=lambda: PAPER_CONDITIONS)
    bowls: tuple[str, ...] = ()
    foods: tuple[str, ...] = ()
    positions: tuple[str, ...] = ()
    distractor_sets: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for kind, names, table in (
            ("bowl", self.bowls, self.conditions.bowls),
            ("food", self.foods, self.conditions.foods),
            ("position", self.positions, self.conditions.positions_m),
            ("distractor set", self.distractor_sets, self.conditions.distractor_sets),
        ):
            for name in names:
                lookup(kind, name, table)

    def chosen(self) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
        """The bowls, foods, positions and distractor sets the sheet shows."""
        conditions = self.conditions
        return (
            self.bowls or tuple(conditions.bowls),
            self.foods or tuple(conditions.foods),
            self.positions or tuple(conditions.positions_m),
            self.distractor_sets or tuple(conditions.distractor_sets),
        )


def sheet_conditions(config: ContactSheetConfig) -> Iterator[SceneConfig]:
    """Every chosen bowl × food × position without distractors, then one scene per
    distractor set (the first bowl, food and position with that set's props)."""
    bowls, foods, positions, distractor_sets = config.chosen()
    common = {"seed": config.seed, "camera": config.camera, "conditions": config.conditions}
    for bowl, food, position in itertools.product(bowls, foods, positions):
        yield SceneConfig(bowl=bowl, food=food, position=position, **common)
    for distractor_set in distractor_sets:
        yield SceneConfig(
            bowl=bowls[0],
            food=foods[0],
            position=positions[0],
            distractors=True,
            distractor_set=distractor_set,
            **common,
        )


def _label(config: SceneConfig) -> str:
    extra = f" + {config.distractor_set}" if config.distractors else ""
    return f"{config.bowl} {config.food} {config.position}{extra}"


def render_tile(config: SceneConfig, settle_s: float) -> np.ndarray:
    """The scene camera's RGB view of `config` with a caption strip above it."""
    scene = build_scene(config)
    sim = FeedingSim(scene, settle_s=settle_s)
    with SceneCamera(scene) as camera:
        rgb = camera.render_rgb(sim.data)
    caption = np.full((_LABEL_HEIGHT_PX, rgb.shape[1], 3), 255, dtype=np.uint8)
    cv2.putText(
        caption,
        _label(config),
        (6, _LABEL_HEIGHT_PX - 7),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.45,
        (20, 20, 20),
        1,
        cv2.LINE_AA,
    )
    return np.vstack([caption, rgb])


def make_contact_sheet(config: ContactSheetConfig) -> Path:
    """Render every chosen condition and write them as one PNG grid: a row per bowl, a
    column per food and position; the distractor scenes on the last rows."""
    _bowls, foods, positions, _distractor_sets = config.chosen()
    columns = len(foods) * len(positions)
    tiles = [
        render_tile(scene, config.settle_s)
        for scene in tqdm(list(sheet_conditions(config)), desc="contact sheet", unit="scene")
    ]
    blank = np.full_like(tiles[0], 255)
    tiles += [blank] * (-len(tiles) % columns)
    rows = [np.hstack(tiles[start : start + columns]) for start in range(0, len(tiles), columns)]
    config.output.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(config.output), np.vstack(rows)[:, :, ::-1]):
        raise OSError(f"{config.output}: could not write the PNG")
    return config.output
