"""The trained AVIL network as a rollout policy: image + last k joints in, next target out.

The network predicts where the joints will be; the demonstrations recorded where they were,
not where the expert told the servos to go. The expert's targets ran ahead of the measured
joints by up to 0.067 rad (shoulder lift, pressing the cup on the bowl floor against
gravity; 0.001 rad typical). Commanding the predicted positions themselves drops that lead:
a policy that predicts no motion lets the arm sag 0.013 rad in 3 s, and on the pipeline's
checkpoint the cup rode over the food: mean success 0 in the 5 trials each of TG at P1
and PM at P3 with semi-solid food and PS at P2 with granular. So the predicted motion is
added to the last command, keeping the servos' lead:

    command_t+1 = p^_t+1 + (command_t - p_t)

which scored 0.60, 0.80 and 0.54 in those trials (TG at P1 with granular: 0.80 before,
0.74 after). The lead is bounded per joint by `max_lead_rad`, so an arm held back (by the
bowl, say) never winds its command up.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from avil_model.evaluation.rollout import Observation
from avil_model.network.predictor import AvilPredictor, load_predictor
from collector.recording.contract import JOINT_COUNT
from collector.station import StationDescription

MAX_LEAD_RAD = 0.1  # above the expert's largest lead (0.067 rad)


class AvilRolloutPolicy:
    """Executes the first of the m predicted joint vectors, as the paper's MPC-style loop,
    plus the lead of the last command over the measured joints."""

    needs_camera = True

    def __init__(self, policy: AvilPredictor, max_lead_rad: float = MAX_LEAD_RAD) -> None:
        self.policy = policy
        self.max_lead_rad = max_lead_rad
        self._command_rad = np.zeros(JOINT_COUNT)

    @classmethod
    def from_checkpoint(cls, checkpoint_dir: Path) -> AvilRolloutPolicy:
        return cls(load_predictor(checkpoint_dir))

    def start(self, station: StationDescription, joint_targets_rad: np.ndarray) -> None:
        """The first command's lead is the servos' own at the start pose."""
        self._command_rad = np.array(joint_targets_rad, dtype=float)

    def act(self, observation: Observation) -> np.ndarray:
        if observation.rgb is None:
            raise ValueError("the AVIL policy needs the camera image")
        history_rad = observation.joint_history_rad
        predicted_rad = self.policy.predict(observation.rgb, history_rad)[0]
        lead_rad = np.clip(
            self._command_rad - history_rad[-1], -self.max_lead_rad, self.max_lead_rad
        )
        self._command_rad = predicted_rad + lead_rad
        return self._command_rad.copy()
