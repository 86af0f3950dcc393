"""Closed-loop rollouts on a feeding station, scored by its ground truth.

A policy acts at the camera rate, as the paper's MPC-style loop does: every frame it sees
the camera image and the last k joint vectors (sampled at the camera rate) and returns the
joint targets for the next frame, which the servos reach over that frame's control ticks.
A rollout ends once the spoon, having been down in the bowl (cup below the rim), has been
lifted `lift_clearance_m` above the rim and held there `hold_s`, or at `timeout_s`. The
station's success score of the food state then is the trial's result, never the policy's
own verdict; a spoon never lifted out and held by the timeout has acquired nothing: score 0.
The rollout drives any `Station` that has ground truth (a simulation); it never sees the
simulator, and neither does the policy.
"""

from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from avil_model.evaluation.rollout_strip import STRIP_PERIOD_S, write_strip
from collector.recording.contract import DEFAULT_CAMERA_HZ
from collector.station import GroundTruth, Station, StationDescription


@dataclass(frozen=True)
class RolloutConfig:
    """When a rollout ends and how it is sampled."""

    camera_hz: float = DEFAULT_CAMERA_HZ  # policy steps per simulated second (the recording rate)
    history_length: int = 4  # k: joint vectors the policy sees
    timeout_s: float = 20.0  # simulated seconds before a trial is cut off
    lift_clearance_m: float = 0.05  # cup this far above the rim counts as lifted out
    hold_s: float = 1.5  # lifted this long ends the trial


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


@dataclass(frozen=True)
class TrialResult:
    """One scored rollout."""

    score: float  # the station's success score after lifting; 0 when never lifted and held
    in_spoon: int
    in_bowl: int
    spilled: int
    elsewhere: int
    lifted: bool  # the spoon was lifted out and held before the timeout
    touched_bowl: bool  # the arm or spoon touched the bowl at some point
    duration_s: float  # on the station's clock

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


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
    description = StationDescription.of(station)
    if description.camera_hz != config.camera_hz:
        raise ValueError(
            f"the rollout steps the policy at {config.camera_hz:g} Hz; the station's camera "
            f"runs at {description.camera_hz:g} Hz"
        )
    ticks_per_frame = description.ticks_per_frame
    truth = _ground_truth(station)
    history = deque([station.joint_positions_rad] * config.history_length, config.history_length)
    looks = policy.needs_camera or strip_path is not None
    strip: list[tuple[float, np.ndarray]] = []
    frames_per_strip_frame = max(1, round(STRIP_PERIOD_S * config.camera_hz))
    policy.start(description, station.joint_targets_rad)
    held_frames, touched, entered = 0, False, False
    frames_to_hold = round(config.hold_s * config.camera_hz)
    for frame_index in range(round(config.timeout_s * config.camera_hz)):
        rgb = None
        if looks:
            frame = station.capture_frame(frame_index)
            rgb = frame.rgb if policy.needs_camera else None
            if strip_path is not None and frame_index % frames_per_strip_frame == 0:
                strip.append((frame.time_s, frame.rgb))
        target = np.asarray(
            policy.act(Observation(frame_index, rgb, np.array(history))), dtype=float
        )
        start = station.joint_targets_rad
        for tick in range(1, ticks_per_frame + 1):
            station.step(start + (target - start) * tick / ticks_per_frame)
            if not touched or tick == ticks_per_frame:  # contacts until the first touch
                truth = _ground_truth(station)
                touched = touched or truth.touches_bowl
        history.append(station.joint_positions_rad)
        entered = entered or truth.cup_height_m < truth.rim_height_m
        lifted_now = entered and truth.cup_height_m > truth.rim_height_m + config.lift_clearance_m
        held_frames = held_frames + 1 if lifted_now else 0
        if held_frames >= frames_to_hold:
            break
    state = truth.food_state
    lifted = held_frames >= frames_to_hold
    score = truth.success_score if lifted else 0.0
    if strip_path is not None:
        write_strip(strip, strip_path, f"{strip_path.stem}: score {score:g}")
    return TrialResult(
        score=score,
        in_spoon=state.in_spoon,
        in_bowl=state.in_bowl,
        spilled=state.spilled,
        elsewhere=state.elsewhere,
        lifted=lifted,
        touched_bowl=touched,
        duration_s=station.time_s,
    )


def _ground_truth(station: Station) -> GroundTruth:
    truth = station.ground_truth()
    if truth is None:
        raise ValueError("a rollout ends and scores by the station's ground truth; it has none")
    return truth
