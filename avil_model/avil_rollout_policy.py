"""The trained AVIL network as a rollout policy: image + last k joints in, next target out."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from avil_model.policy import Policy as TrainedPolicy
from avil_model.policy import load_policy
from avil_model.rollout import Observation
from collector.sim import FeedingSim


class AvilRolloutPolicy:
    """Executes the first of the m predicted joint vectors, as the paper's MPC-style loop."""

    needs_camera = True

    def __init__(self, policy: TrainedPolicy) -> None:
        self.policy = policy

    @classmethod
    def from_checkpoint(cls, checkpoint_dir: Path) -> AvilRolloutPolicy:
        return cls(load_policy(checkpoint_dir))

    def start(self, sim: FeedingSim) -> None:
        """Nothing to reset: the network sees only the current frame and joint history."""

    def act(self, observation: Observation) -> np.ndarray:
        if observation.rgb is None:
            raise ValueError("the AVIL policy needs the camera image")
        return self.policy.predict(observation.rgb, observation.joint_history_rad)[0]
