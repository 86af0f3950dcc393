"""`scene_seed`: the scene seed of one trial of a condition, as the evaluation grid and the
Gymnasium environment draw it."""

from __future__ import annotations

import hashlib


def scene_seed(base_seed: int, bowl: str, food: str, position: str, trial_index: int) -> int:
    """The `SceneConfig.seed` (bowl jitter, food packing, distractor placement) of trial
    `trial_index` of a condition: deterministic per scene and trial, independent of the
    method and of how many other conditions and trials run beside it."""
    text = f"{base_seed}/{bowl}/{food}/{position}/{trial_index}"
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "little")
