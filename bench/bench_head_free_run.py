"""Where the action head alone takes the cup: driven on its own output, without physics.

`python bench/bench_head_free_run.py CHECKPOINT [POSITION]` builds the TG scenes at POSITION
(P1) for seeds 1-8, gives the head the exact centre of the bowl's box (so f1 plays no part)
and the start pose as its history, and runs it for the rollout's timeout feeding each
predicted joint vector back as the next measured one; the cup's place comes from forward
kinematics, no physics. Like `bench_rollout_bowl_offset.py` it prints per seed the bowl's
placement jitter and the cup's mean offset from the bowl's centre while more than
`DOWN_BELOW_RIM_M` below the rim, then the slopes against the placement and, last, the mean
distance in metres: how well the head itself follows the bowl, apart from the physics.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np
import torch
from bench_rollout_bowl_offset import DOWN_BELOW_RIM_M, SEEDS, print_placement_fit

from avil_model.evaluation.rollout import RolloutConfig
from avil_model.network.predictor import load_predictor
from collector.sim.bowl import rim_height_m
from collector.sim.bowl_box import bowl_box_px
from collector.sim.conditions import POSITIONS_M
from collector.sim.robot import START_QPOS_RAD
from collector.sim.scene import Scene, build_scene
from collector.sim.scene_config import SceneConfig


def box_centre_xy(scene: Scene) -> torch.Tensor:
    """(1, 2) centre of the bowl's exact box in normalized image coordinates."""
    size_px = [scene.intrinsics.width_px, scene.intrinsics.height_px]
    centre = np.array(bowl_box_px(scene).centre_px) / size_px
    return torch.tensor(centre[None], dtype=torch.float32)


def main() -> None:
    if not 2 <= len(sys.argv) <= 3:
        raise SystemExit(__doc__)
    position = sys.argv[2] if len(sys.argv) > 2 else "P1"
    policy = load_predictor(Path(sys.argv[1]))
    rollout = RolloutConfig()
    nominal_m = np.array(POSITIONS_M[position])
    jitters_m, offsets_m = [], []
    for seed in SEEDS:
        scene = build_scene(SceneConfig(bowl="TG", position=position, seed=seed))
        data = mujoco.MjData(scene.model)
        centre = box_centre_xy(scene)
        history_rad = [START_QPOS_RAD.copy()] * policy.config.history_steps
        down_xy_m = []
        for _ in range(round(rollout.timeout_s * rollout.camera_hz)):
            history = torch.as_tensor(
                policy.normalization.normalize(np.array(history_rad)), dtype=torch.float32
            )
            with torch.inference_mode():
                predicted = policy.network.head(centre, history[None])
            next_rad = policy.normalization.denormalize(predicted)[0, 0].double().numpy()
            history_rad = [*history_rad[1:], next_rad]
            data.qpos[scene.joint_qpos_adr] = history_rad[-1]
            mujoco.mj_kinematics(scene.model, data)
            cup_m = data.xpos[scene.cup_body_id]
            if cup_m[2] < rim_height_m(scene.bowl) - DOWN_BELOW_RIM_M:
                down_xy_m.append(cup_m[:2].copy())
        if not down_xy_m:
            print(f"seed {seed}: the cup never went {DOWN_BELOW_RIM_M} m below the rim")
            continue
        jitters_m.append(scene.bowl_xy_m - nominal_m)
        offsets_m.append(np.mean(down_xy_m, axis=0) - scene.bowl_xy_m)
        print(
            f"seed {seed}: bowl jitter {np.round(jitters_m[-1], 3)} m, cup from the bowl's "
            f"centre {np.round(offsets_m[-1], 3)} m",
            flush=True,
        )
    print_placement_fit(jitters_m, offsets_m, f"TG at {position}, head alone")


if __name__ == "__main__":
    main()
