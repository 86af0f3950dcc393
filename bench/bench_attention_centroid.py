"""How far f1's centroid lands from the bowl's centre, per bowl and food, for tolerances.

`python bench/bench_attention_centroid.py CHECKPOINT` renders the first camera frame of
every bowl x food scene at P1-P3 (seeds 1 and 2) and of the distractor scenes (TG at P1,
each food, seeds 1-6), runs the checkpoint's f1 and prints, per condition and argmax
tolerance, the mean distance of the centroid from the centre of the exact bowl box, in
normalized image coordinates (x / width, y / height). The last line is the figure: that
distance at the checkpoint's own tolerance, averaged over every condition but TG with
granular food (zero-shot for a model trained on it).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch

from avil_model.network.avil_network import attention_centroid
from avil_model.network.predictor import load_predictor
from collector.sim.bowl_box import bowl_box_px
from collector.sim.conditions import BOWLS, FOODS
from collector.sim.feeding_sim import FeedingSim
from collector.sim.render import SceneCamera
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig

TOLERANCES = (0.01, 0.05, 0.1, 0.2, 0.3, 0.5)
POSITIONS = ("P1", "P2", "P3")
SEEDS = (1, 2)
DISTRACTOR_SEEDS = (1, 2, 3, 4, 5, 6)


def first_frame_and_centre(scene_config: SceneConfig) -> tuple[np.ndarray, np.ndarray]:
    """The camera's first RGB frame and the bowl box centre in normalized image coords."""
    scene = build_scene(scene_config)
    sim = FeedingSim(scene)
    camera = SceneCamera(scene)
    try:
        rgb = camera.render_rgb(sim.data)
    finally:
        camera.close()
    box = bowl_box_px(scene)
    height_px, width_px = rgb.shape[:2]
    centre = np.array(box.centre_px) / [width_px, height_px]
    return rgb, centre


def conditions() -> dict[str, list[SceneConfig]]:
    """Scenes per condition label: every bowl x food, then TG at P1 with distractors."""
    scenes = {
        f"{bowl} {food}": [
            SceneConfig(bowl=bowl, food=food, position=position, seed=seed)
            for position in POSITIONS
            for seed in SEEDS
        ]
        for bowl in BOWLS
        for food in FOODS
    }
    for food in FOODS:
        scenes[f"TG {food} distractors"] = [
            SceneConfig(bowl="TG", food=food, position="P1", seed=seed, distractors=True)
            for seed in DISTRACTOR_SEEDS
        ]
    return scenes


def main() -> None:
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    policy = load_predictor(Path(sys.argv[1]))
    own = policy.config.argmax_tolerance
    tolerances = sorted({*TOLERANCES, own})
    zero_shot_errors = []
    for label, scene_configs in conditions().items():
        errors: dict[float, list[float]] = {tolerance: [] for tolerance in tolerances}
        for scene_config in scene_configs:
            rgb, centre = first_frame_and_centre(scene_config)
            with torch.inference_mode():
                logits = policy.network.attention(policy.image_input(rgb))
            for tolerance in tolerances:
                centroid = attention_centroid(logits, tolerance)[0].double().numpy()
                errors[tolerance].append(float(np.linalg.norm(centroid - centre)))
        row = "  ".join(f"{t:g}: {np.mean(errors[t]):.3f}" for t in tolerances)
        print(f"{label:<26} centroid to bowl centre by tolerance  {row}", flush=True)
        if label != "TG granular":
            zero_shot_errors.append(np.mean(errors[own]))
    print(
        f"zero-shot conditions, centroid to bowl centre at tolerance {own:g}: "
        f"{np.mean(zero_shot_errors):.3f}"
    )


if __name__ == "__main__":
    main()
