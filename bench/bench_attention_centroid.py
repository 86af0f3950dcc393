"""How far f1's centroid lands from the bowl's centre, per bowl, for argmax tolerances.

`python bench/bench_attention_centroid.py CHECKPOINT` renders the first camera frame of
granular scenes of every bowl at P1-P3 (seeds 1 and 2), runs the checkpoint's f1 and
prints, per bowl and tolerance, the mean distance of the centroid from the centre of the
exact bowl box, in normalized image coordinates (x / width, y / height). The last line is
the figure: that distance at the checkpoint's own tolerance, averaged over the plastic
bowls (zero-shot for a model trained on TG).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch

from avil_model.network import attention_centroid
from avil_model.policy import load_policy
from collector.bowl_box import bowl_box_px
from collector.conditions import BOWLS
from collector.render import SceneCamera
from collector.scene import build_scene
from collector.scene_config import SceneConfig
from collector.sim import FeedingSim

TOLERANCES = (0.01, 0.05, 0.1, 0.2, 0.3, 0.5)
POSITIONS = ("P1", "P2", "P3")
SEEDS = (1, 2)


def first_frame_and_centre(bowl: str, position: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The camera's first RGB frame and the bowl box centre in normalized image coords."""
    scene = build_scene(SceneConfig(bowl=bowl, food="granular", position=position, seed=seed))
    sim = FeedingSim(scene)
    camera = SceneCamera(scene)
    try:
        rgb = camera.render_rgb(sim.data)
    finally:
        camera.close()
    box = bowl_box_px(scene)
    height_px, width_px = rgb.shape[:2]
    centre = np.array(
        [(box.x_min + box.x_max) / 2 / width_px, (box.y_min + box.y_max) / 2 / height_px]
    )
    return rgb, centre


def main() -> None:
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    policy = load_policy(Path(sys.argv[1]))
    tolerances = sorted({*TOLERANCES, policy.config.argmax_tolerance})
    errors: dict[str, dict[float, list[float]]] = {}
    for bowl in BOWLS:
        errors[bowl] = {tolerance: [] for tolerance in tolerances}
        for position in POSITIONS:
            for seed in SEEDS:
                rgb, centre = first_frame_and_centre(bowl, position, seed)
                with torch.inference_mode():
                    logits = policy.network.attention(policy.image_input(rgb))
                for tolerance in tolerances:
                    centroid = attention_centroid(logits, tolerance)[0].double().numpy()
                    errors[bowl][tolerance].append(float(np.linalg.norm(centroid - centre)))
        row = "  ".join(f"{t:g}: {np.mean(errors[bowl][t]):.3f}" for t in tolerances)
        print(f"{bowl}  centroid to bowl centre by tolerance  {row}")
    own = policy.config.argmax_tolerance
    plastic = [np.mean(errors[bowl][own]) for bowl in BOWLS if bowl != "TG"]
    print(f"plastic bowls, centroid to bowl centre at tolerance {own:g}: {np.mean(plastic):.3f}")


if __name__ == "__main__":
    main()
