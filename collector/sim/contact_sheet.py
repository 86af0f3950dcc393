"""A contact sheet: the scene camera's view of every bowl × food × position in one PNG."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from collector.sim.conditions import BOWLS, FOODS, POSITIONS_M
from collector.sim.feeding_sim import SETTLE_S, FeedingSim
from collector.sim.render import SceneCamera
from collector.sim.scene import build_scene
from collector.sim.scene_config import CameraConfig, SceneConfig

_LABEL_HEIGHT_PX = 22


@dataclass(frozen=True)
class ContactSheetConfig:
    """What the sheet shows and where it goes."""

    output: Path = Path("contact_sheet.png")
    camera: CameraConfig = field(default_factory=CameraConfig)
    seed: int = 0
    settle_s: float = SETTLE_S  # let the food fall into a heap before the picture


def sheet_conditions(seed: int) -> Iterator[SceneConfig]:
    """Every bowl × food × position without distractors, then one scene with them."""
    for bowl, food, position in itertools.product(BOWLS, FOODS, POSITIONS_M):
        yield SceneConfig(bowl=bowl, food=food, position=position, seed=seed)
    yield SceneConfig(seed=seed, distractors=True)


def _label(config: SceneConfig) -> str:
    extra = " + distractors" if config.distractors else ""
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
    """Render every condition and write them as one PNG grid: a row per bowl, a column per
    food and position; the distractor scene on a last row."""
    columns = len(FOODS) * len(POSITIONS_M)
    conditions = [
        SceneConfig.from_dict({**scene.to_dict(), "camera": config.camera.__dict__})
        for scene in sheet_conditions(config.seed)
    ]
    tiles = [
        render_tile(scene, config.settle_s)
        for scene in tqdm(conditions, desc="contact sheet", unit="scene")
    ]
    blank = np.full_like(tiles[0], 255)
    tiles += [blank] * (-len(tiles) % columns)
    rows = [np.hstack(tiles[start : start + columns]) for start in range(0, len(tiles), columns)]
    config.output.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(config.output), np.vstack(rows)[:, :, ::-1]):
        raise OSError(f"{config.output}: could not write the PNG")
    return config.output
