"""The trained AVIL network as a rollout policy: image + last k joints in, next target out.

The network predicts where the joints will be; the demonstrations recorded where they were,
not where the expert told the servos to go, and the servos' targets run ahead of the
measured joints (most where the cup presses on the bowl floor against gravity). Commanding
the predicted positions themselves would drop that lead and let the arm sag, so the
predicted motion is added to the last command, keeping the lead:

    command_t+1 = p^_t+1 + (command_t - p_t)

The lead is bounded per joint by `max_lead_rad`, so an arm held back (by the bowl, say)
never winds its command up. docs/decisions/015-servo-lead-in-rollouts.md has the trials
that decided it.

The frames of a rollout come in order, so f1's centroid is followed from frame to frame
(`CentroidTracker`): a prop that outshines the half-hidden bowl in the scoop does not pull
the centroid, and the spoon, away to it (docs/decisions/032-centroid-tracking.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from avil_model.evaluation.rollout import Observation
from avil_model.network.centroid_tracker import TRACK_RADIUS, CentroidTracker
from avil_model.network.predictor import AvilPredictor, load_predictor
from collector.recording.contract import JOINT_COUNT
from collector.station import StationDescription

MAX_LEAD_RAD = 0.1  # above the largest lead the scripted expert's demonstrations show


class AvilRolloutPolicy:
    """Executes the first of the m predicted joint vectors, as the paper's MPC-style loop,
    plus the lead of the last command over the measured joints."""

    needs_camera = True

    def __init__(
        self,
        policy: AvilPredictor,
        max_lead_rad: float = MAX_LEAD_RAD,
        track_radius: float | None = TRACK_RADIUS,
    ) -> None:
        """`track_radius`: how far (normalized image coordinates) f1's centroid may move
        from the last frame's before the peak is looked for near the last centroid instead
        (`CentroidTracker`); None takes f1's own centroid on every frame."""
        self.policy = policy
        self.max_lead_rad = max_lead_rad
        self._command_rad = np.zeros(JOINT_COUNT)
        self._tracker = (
            None
            if track_radius is None
            else CentroidTracker(policy.config.argmax_tolerance, track_radius)
        )

    @classmethod
    def from_checkpoint(cls, checkpoint_dir: Path) -> AvilRolloutPolicy:
        return cls(load_predictor(checkpoint_dir))

    def start(self, station: StationDescription, joint_targets_rad: np.ndarray) -> None:
        """The first command's lead is the servos' own at the start pose; the first frame's
        centroid is searched in the whole image."""
        self._command_rad = np.array(joint_targets_rad, dtype=float)
        if self._tracker is not None:
            self._tracker.reset()

    def act(self, observation: Observation) -> np.ndarray:
        if observation.rgb is None:
            raise ValueError("the AVIL policy needs the camera image")
        history_rad = observation.joint_history_rad
        predicted_rad = self.policy.predict(observation.rgb, history_rad, self._tracker)[0]
        lead_rad = np.clip(
            self._command_rad - history_rad[-1], -self.max_lead_rad, self.max_lead_rad
        )
        self._command_rad = predicted_rad + lead_rad
        return self._command_rad.copy()
