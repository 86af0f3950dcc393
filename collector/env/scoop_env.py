"""`ScoopEnv` (`avil/Scoop-v0`): one trial of the evaluation grid as a Gymnasium episode.

The environment runs on the station seam: a `SimStation` over the scene, stepped by the
same `TrialStepper` the evaluation's rollout steps, so an episode ends and scores exactly
as an `avil-eval` trial does.

- **Step**: one camera frame (1/30 s). The action's joint targets are reached at the end of
  the frame, the servos ramped to them over its control ticks, as the rollout does.
- **Action**: the next joint targets, absolute, in rad, within the arm model's joint limits
  (`Box` of shape (6,), JOINT_NAMES order). Absolute, not deltas, because that is what every
  policy of this project returns (AVIL's head, the baseline, the scripted expert's servo
  targets) and what a recording's next joint vector is: a policy trained on the recordings,
  or one written for `avil-eval`, acts here unchanged, and a delta policy is one
  `gymnasium.wrappers` `TransformAction` away. An action outside the joint limits is
  refused (Gymnasium's `InvalidAction`), not clipped.
- **Observation**: a `Dict` of `image`, the scene camera's RGB at the recorded size
  ((240, 320, 3) uint8 by default), and `joint_positions_rad`, the six measured joints,
  both of the instant the frame shows (`collector.env.spaces`).
- **End**: terminated once the spoon, having been down in the bowl, has been lifted out and
  held (`TrialConfig.lift_clearance_m`, `hold_s`); truncated at `TrialConfig.timeout_s`.
  A `step` after either is refused (Gymnasium's `ResetNeeded`): the trial is scored.
- **Reward**: the trial's score, the paper's success score of the food state (1 acquired
  and clean, 0.7 acquired with spillage, 0 failed), on the step that terminates; 0 on
  every other step and at truncation, so an episode's return is its `avil-eval` score.
- **Info**: `food_state` (pieces in the spoon, in the bowl, spilled, elsewhere, now),
  `success_score` (the paper's score of that food state now, lifted or not),
  `lifted_and_held`, `touched_bowl`, `time_s`, and the episode's `trial_index` and
  `scene_seed`.
- **Seeding**: `reset(seed=s)` is trial 0 of `avil-eval --seed s` for this condition: its
  scene seed (bowl jitter, food packing, distractor placement) is `scene_seed(s, bowl,
  food, position, 0)`, as the grid draws it. A `reset()` without a seed is the next trial
  (1, 2, ...); `options={"trial_index": i}` picks trial i. Without any seed the base seed
  is drawn from the environment's `np_random`. Each reset builds that trial's scene and
  lets the food settle (about a second).
"""

from __future__ import annotations

import dataclasses
import sys
from typing import Any, ClassVar

import gymnasium
import numpy as np

from collector.env.spaces import (
    action_space,
    joint_limits_rad,
    observation_space,
    scoop_observation,
)
from collector.recording.contract import DEFAULT_CAMERA_HZ
from collector.sim.conditions import PAPER_CONDITIONS, ConditionSet
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.scene_seed import scene_seed
from collector.sim.station import SimStation
from collector.station.trial import TrialConfig, TrialStepper

RESET_OPTIONS = ("trial_index",)


class ScoopEnv(gymnasium.Env[dict[str, np.ndarray], np.ndarray]):
    """Scoop food from a bowl with the spoon on a simulated UR5e, one trial per episode."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": DEFAULT_CAMERA_HZ,
    }

    def __init__(
        self,
        bowl: str = "TG",
        food: str = "granular",
        position: str = "P1",
        distractors: bool = False,
        render_mode: str | None = None,
        *,
        bowl_fixed: bool = True,
        trial: TrialConfig | None = None,
        conditions: ConditionSet = PAPER_CONDITIONS,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise gymnasium.error.UnsupportedMode(
                f"render_mode {render_mode!r}: valid: {', '.join(self.metadata['render_modes'])}"
            )
        self.render_mode = render_mode
        # Looks the names up: an unknown one fails here, with the valid names listed.
        self.scene_config = SceneConfig(
            bowl=bowl,
            food=food,
            position=position,
            distractors=distractors,
            bowl_fixed=bowl_fixed,
            conditions=conditions,
        )
        self.trial_config = trial or TrialConfig()
        self.metadata = {**self.metadata, "render_fps": self.trial_config.camera_hz}
        limits_rad = joint_limits_rad(self.scene_config.robot_mjcf)
        self.action_space = action_space(limits_rad)
        self.observation_space = observation_space(self.scene_config.camera, limits_rad)
        self._station: SimStation | None = None
        self._trial: TrialStepper | None = None
        self._base_seed: int | None = None
        self._trial_index = 0
        self._rgb: np.ndarray | None = None  # the last observation's image

    @property
    def station(self) -> SimStation | None:
        """The episode's station (its ground truth, its scene); None before the first reset."""
        return self._station

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(
                f"unknown reset options {', '.join(unknown)}; valid: {', '.join(RESET_OPTIONS)}"
            )
        if seed is not None:
            self._base_seed, self._trial_index = seed, 0
        elif self._base_seed is None:
            self._base_seed, self._trial_index = int(self.np_random.integers(2**31)), 0
        else:
            self._trial_index += 1
        if "trial_index" in options:
            index = options["trial_index"]
            if not isinstance(index, int | np.integer) or index < 0:
                raise ValueError(f"reset option trial_index must be an int >= 0, got {index!r}")
            self._trial_index = int(index)
        config = self.scene_config
        seeded = dataclasses.replace(
            config,
            seed=scene_seed(
                self._base_seed, config.bowl, config.food, config.position, self._trial_index
            ),
        )
        self._close_station()
        self._station = SimStation(FeedingSim(build_scene(seeded)), self.trial_config.camera_hz)
        self._trial = TrialStepper(self._station, self.trial_config)
        return self._observe(), self._info()

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        trial = self._trial
        if trial is None:
            raise gymnasium.error.ResetNeeded("Cannot call env.step() before calling env.reset()")
        if trial.done:
            raise gymnasium.error.ResetNeeded(
                "Cannot call env.step() after the episode has terminated or truncated; "
                "call env.reset() first"
            )
        if not self.action_space.contains(action):
            raise gymnasium.error.InvalidAction(
                f"{_one_line(action)} ({type(action).__name__}) invalid: the action is the "
                f"next joint targets, {self.action_space}"
            )
        trial.step_frame(np.asarray(action, dtype=np.float64))
        return (
            self._observe(),
            float(trial.score),
            trial.lifted_and_held,
            trial.timed_out,
            self._info(),
        )

    def render(self) -> np.ndarray | None:
        """The last observation's camera image (`rgb_array`); None without a render mode."""
        if self.render_mode is None or self._rgb is None:
            return None
        return self._rgb.copy()

    def close(self) -> None:
        self._close_station()
        self._trial = None

    def _observe(self) -> dict[str, np.ndarray]:
        assert self._station is not None and self._trial is not None
        frame = self._station.capture_frame(self._trial.frame_index)
        self._rgb = frame.rgb
        return scoop_observation(frame.rgb, frame.joint_positions_rad)

    def _info(self) -> dict[str, Any]:
        assert self._station is not None and self._trial is not None
        truth = self._trial.ground_truth
        return {
            "food_state": truth.food_state.to_dict(),
            "success_score": float(truth.success_score),
            "lifted_and_held": self._trial.lifted_and_held,
            "touched_bowl": self._trial.touched_bowl,
            "time_s": self._station.time_s,
            "trial_index": self._trial_index,
            "scene_seed": self._station.scene.config.seed,
        }

    def _close_station(self) -> None:
        if self._station is not None:
            self._station.close()
            self._station = None


def _one_line(value: object) -> str:
    """`value` on one line, however long (numpy wraps long arrays)."""
    if isinstance(value, np.ndarray):
        return np.array2string(value, separator=", ", max_line_width=sys.maxsize)
    return repr(value).replace("\n", " ")
