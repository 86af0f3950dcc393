"""Closed-loop rollouts on a feeding station, scored by its ground truth.

A policy acts at the camera rate, as the paper's MPC-style loop does: every frame it sees
the camera image and the last k joint vectors (sampled at the camera rate) and returns the
joint targets for the next frame, which the servos reach over that frame's control ticks.
The trial itself, the stepping of each frame, its end (lifted out and held, or the timeout)
and its score, is `collector.station.trial.TrialStepper`, which the Gymnasium environment
steps too: the score is the station's, never the policy's own verdict. The rollout drives
any `Station` that has ground truth (a simulation); it never sees the simulator, and
neither does the policy.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from avil_model.evaluation.rollout_strip import STRIP_PERIOD_S, write_strip
from collector.station import Station, StationDescription
from collector.station.trial import TrialConfig, TrialResult, TrialStepper


@dataclass(frozen=True)
class RolloutConfig(TrialConfig):
    """When a rollout ends and how it is sampled (`TrialConfig`), and what a policy sees."""

    history_length: int = 4  # k: joint vectors the policy sees


@dataclass(frozen=True)
class Observation:
    """What a policy gets each frame: what a real station could give it too."""

    frame_index: int
    rgb: np.ndarray | None  # (H, W, 3) uint8, None for policies that do not look
    joint_history_rad: np.ndarray  # (k, 6), oldest first, JOINT_NAMES order


class Policy(Protocol):
    """Anything that maps observations to joint targets, one camera frame at a time."""

    needs_camera: bool

    def start(self, station: StationDescription, joint_targets_rad: np.ndarray) -> None:
        """Called once before the first frame, with the station's camera and rates and the
        joint targets the arm holds (its start pose)."""

    def act(self, observation: Observation) -> np.ndarray:
        """Joint targets (6,) in rad for the end of this frame period."""


def run_rollout(
    station: Station,
    policy: Policy,
    config: RolloutConfig | None = None,
    strip_path: Path | None = None,
) -> TrialResult:
    """Run `policy` on `station`, from the state it is in (freshly reset), in closed loop
    until lifted-and-held or timeout, and score it; with `strip_path`, also write an image
    strip of the camera across the trial there. The station's camera rate must be the
    rollout's, and the station must have ground truth: the trial ends and scores by it."""
    config = config or RolloutConfig()
    trial = TrialStepper(station, config)
    history = deque([station.joint_positions_rad] * config.history_length, config.history_length)
    looks = policy.needs_camera or strip_path is not None
    strip: list[tuple[float, np.ndarray]] = []
    frames_per_strip_frame = max(1, round(STRIP_PERIOD_S * config.camera_hz))
    policy.start(trial.description, station.joint_targets_rad)
    while not trial.done:
        frame_index = trial.frame_index
        rgb = None
        if looks:
            frame = station.capture_frame(frame_index)
            rgb = frame.rgb if policy.needs_camera else None
            if strip_path is not None and frame_index % frames_per_strip_frame == 0:
                strip.append((frame.time_s, frame.rgb))
        observation = Observation(frame_index, rgb, np.array(history))
        trial.step_frame(np.asarray(policy.act(observation), dtype=float))
        history.append(station.joint_positions_rad)
    result = trial.result()
    if strip_path is not None:
        write_strip(strip, strip_path, f"{strip_path.stem}: score {result.score:g}")
    return result
