"""`GymnasiumPolicy`: a policy written for the Gymnasium environment, as an evaluation policy.

A policy for `avil/Scoop-v0` maps the environment's observation (`collector.env.spaces`:
the camera image and the measured joints) to its action (the next joint targets, absolute,
rad). The rollout's `Observation` holds the same image and, last in its history, the same
joints, and the rollout executes joint targets as the environment does (one
`TrialStepper`), so wrapping such a policy is all it takes to evaluate it with `avil-eval`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from avil_model.evaluation.rollout import Observation
from collector.env.spaces import scoop_observation
from collector.station import StationDescription


class ScoopEnvPolicy(Protocol):
    """A policy in the environment's terms."""

    def reset(self) -> None:
        """Before each episode."""

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """The environment's observation in, its action (6 joint targets, rad) out."""


class GymnasiumPolicy:
    """`policy` as a rollout `Policy`: it looks at every frame, and is reset at each start."""

    needs_camera = True

    def __init__(self, policy: ScoopEnvPolicy, name: str | None = None) -> None:
        self.policy = policy
        self.name = name or getattr(policy, "name", None)

    def start(self, station: StationDescription, joint_targets_rad: np.ndarray) -> None:
        self.policy.reset()

    def act(self, observation: Observation) -> np.ndarray:
        if observation.rgb is None:
            raise ValueError("a Gymnasium policy observes the camera image")
        seen = scoop_observation(observation.rgb, observation.joint_history_rad[-1])
        return np.asarray(self.policy.act(seen), dtype=np.float64)
