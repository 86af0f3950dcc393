"""Closed-loop rollouts in simulation, scored by the physics.

A policy acts at the camera rate, as the paper's MPC-style loop does: every frame it sees
the camera image and the last k joint vectors (sampled at the camera rate) and returns the
joint targets for the next frame, which the servos reach over that frame's control ticks.
A rollout ends once the spoon, having been down in the bowl (cup below the rim), has been
lifted `lift_clearance_m` above the rim and held there `hold_s`, or at `timeout_s`. The
scene's success score of the food state then is the trial's result, never the policy's own
verdict; a spoon never lifted out and held by the timeout has acquired nothing: score 0.
"""

from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol

import mujoco
import numpy as np

from avil_model.evaluation.rollout_strip import STRIP_PERIOD_S, write_strip
from collector.recording.contract import DEFAULT_CAMERA_HZ
from collector.sim.bowl import rim_height_m
from collector.sim.feeding_sim import FeedingSim
from collector.sim.render import SceneCamera, pose_at
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig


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
    """What a policy gets each frame. `sim` is privileged access, for the baseline only."""

    frame_index: int
    rgb: np.ndarray | None  # (H, W, 3) uint8, None for policies that do not look
    joint_history_rad: np.ndarray  # (k, 6), oldest first, JOINT_NAMES order
    sim: FeedingSim


class Policy(Protocol):
    """Anything that maps observations to joint targets, one camera frame at a time."""

    needs_camera: bool

    def start(self, sim: FeedingSim) -> None:
        """Called once after the scene is reset, before the first frame."""

    def act(self, observation: Observation) -> np.ndarray:
        """Joint targets (6,) in rad for the end of this frame period."""


@dataclass(frozen=True)
class TrialResult:
    """One scored rollout."""

    score: float  # the scene's success score after lifting; 0 when never lifted and held
    in_spoon: int
    in_bowl: int
    spilled: int
    elsewhere: int
    lifted: bool  # the spoon was lifted out and held before the timeout
    touched_bowl: bool  # the arm or spoon touched the bowl at some point
    duration_s: float  # simulated

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _cup_height_m(sim: FeedingSim) -> float:
    return float(sim.data.xpos[sim.scene.cup_body_id][2])


def run_rollout(
    scene_config: SceneConfig,
    policy: Policy,
    config: RolloutConfig | None = None,
    strip_path: Path | None = None,
) -> TrialResult:
    """Build the scene, run `policy` in closed loop until lifted-and-held or timeout, score;
    with `strip_path`, also write an image strip of the camera across the trial there."""
    config = config or RolloutConfig()
    scene = build_scene(scene_config)
    sim = FeedingSim(scene)
    ticks_per_frame = round(scene_config.control_rate_hz / config.camera_hz)
    lifted_height_m = rim_height_m(scene.bowl) + config.lift_clearance_m
    history = deque([sim.joint_positions_rad] * config.history_length, config.history_length)
    camera = SceneCamera(scene) if policy.needs_camera or strip_path else None
    strip: list[tuple[float, np.ndarray]] = []
    frames_per_strip_frame = max(1, round(STRIP_PERIOD_S * config.camera_hz))
    snapshot = mujoco.MjData(scene.model)
    policy.start(sim)
    held_frames, touched, entered = 0, False, False
    frames_to_hold = round(config.hold_s * config.camera_hz)
    try:
        for frame_index in range(round(config.timeout_s * config.camera_hz)):
            rgb = None
            if camera is not None:
                pose_at(scene.model, snapshot, sim.data.qpos)
                image = camera.render_rgb(snapshot)
                rgb = image if policy.needs_camera else None
                if strip_path is not None and frame_index % frames_per_strip_frame == 0:
                    strip.append((sim.time_s, image))
            target = np.asarray(
                policy.act(Observation(frame_index, rgb, np.array(history), sim)), dtype=float
            )
            start = sim.joint_targets_rad
            for tick in range(1, ticks_per_frame + 1):
                sim.step(start + (target - start) * tick / ticks_per_frame)
                touched = touched or sim.spoon_or_arm_touches_bowl()
            history.append(sim.joint_positions_rad)
            entered = entered or _cup_height_m(sim) < rim_height_m(scene.bowl)
            lifted_now = entered and _cup_height_m(sim) > lifted_height_m
            held_frames = held_frames + 1 if lifted_now else 0
            if held_frames >= frames_to_hold:
                break
    finally:
        if camera is not None:
            camera.close()
    state = sim.food_state()
    lifted = held_frames >= frames_to_hold
    score = sim.success_score() if lifted else 0.0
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
        duration_s=sim.time_s,
    )
