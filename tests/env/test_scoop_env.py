"""`avil/Scoop-v0`: Gymnasium's own checker passes, a reset draws the grid's scene, an episode
scores as the evaluation's trial does, and bad input gets Gymnasium's errors on one line."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import collector.env
from avil_model.evaluation.baseline import BaselinePolicy, SimBowlDetector
from avil_model.evaluation.grid import GridSpec, build_grid
from avil_model.evaluation.rollout import Observation
from avil_model.evaluation.runner import run_trial
from collector.env.spaces import IMAGE_KEY, JOINTS_KEY
from collector.sim.feeding_sim import FeedingSim
from collector.sim.scene import build_scene
from collector.sim.station import SimStation
from collector.station import StationDescription
from collector.station.trial import TrialConfig

SHORT = TrialConfig(timeout_s=0.5)  # 15 frames
ACTION_SPACE_ADVICE = "we recommend using a symmetric and normalized space"


def make(**kwargs: object) -> gymnasium.Env:
    return gymnasium.make(collector.env.SCOOP_ENV_ID, **kwargs)


def grid_trials(bowl: str, food: str, position: str, trials: int, seed: int = 0) -> list:
    spec = GridSpec(
        methods=("baseline",),
        bowls=(bowl,),
        foods=(food,),
        positions=(position,),
        trials=trials,
        distractor_test=False,
        base_seed=seed,
    )
    return build_grid(spec)


def test_gymnasiums_env_checker_passes_with_only_its_advice_on_absolute_actions() -> None:
    env = make(
        bowl="PS",
        food="liquid",
        position="P2",
        distractors=True,
        render_mode="rgb_array",
        trial=SHORT,
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught if ACTION_SPACE_ADVICE not in str(w.message)] == []
    observation, info = env.reset(seed=0)
    assert observation[IMAGE_KEY].shape == (240, 320, 3)
    assert observation[IMAGE_KEY].dtype == np.uint8
    assert observation[JOINTS_KEY].shape == (6,)
    np.testing.assert_array_equal(env.render(), observation[IMAGE_KEY])
    assert info["food_state"]["in_bowl"] > 0 and info["success_score"] == 0.0
    env.close()
    env.close()


def test_reset_draws_the_scene_of_the_grids_trial() -> None:
    env = make(bowl="PM", food="semi-solid", position="P3", trial=SHORT)
    trials = grid_trials("PM", "semi-solid", "P3", trials=3, seed=7)
    observation, info = env.reset(seed=7)
    assert (info["trial_index"], info["scene_seed"]) == (0, trials[0].seed)
    with SimStation(FeedingSim(build_scene(trials[0].scene_config()))) as station:
        grid_frame = station.capture_frame(0)
    np.testing.assert_array_equal(observation[IMAGE_KEY], grid_frame.rgb)
    np.testing.assert_array_equal(observation[JOINTS_KEY], grid_frame.joint_positions_rad)
    _, info = env.reset()
    assert (info["trial_index"], info["scene_seed"]) == (1, trials[1].seed)
    _, info = env.reset(options={"trial_index": 2})
    assert (info["trial_index"], info["scene_seed"]) == (2, trials[2].seed)
    env.close()


def test_an_episode_driven_by_the_baseline_scores_as_its_evaluation_trial() -> None:
    """The environment and the rollout step one trial the same way: the baseline's episode
    returns its avil-eval row's score, food state and duration."""
    (trial,) = grid_trials("TG", "granular", "P1", trials=1)
    row = run_trial(trial).row
    env = make(bowl="TG", food="granular", position="P1")
    env.reset(seed=0)
    station = env.unwrapped.station
    policy = BaselinePolicy(SimBowlDetector(station))
    policy.start(StationDescription.of(station), station.joint_targets_rad)
    history = np.zeros((4, 6))
    rewards, frame_index = [], 0
    terminated = truncated = False
    while not (terminated or truncated):
        action = policy.act(Observation(frame_index, None, history))
        _, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        frame_index += 1
    assert terminated == row["lifted"] and truncated == (not row["lifted"])
    assert sum(rewards) == row["score"] == rewards[-1]
    assert info["food_state"] == {key: row[key] for key in info["food_state"]}
    assert info["touched_bowl"] == row["touched_bowl"]
    assert info["time_s"] == pytest.approx(row["duration_s"])
    env.close()


def test_bad_input_gets_gymnasiums_errors_on_one_line() -> None:
    env = make(trial=TrialConfig(timeout_s=2 / 30))
    with pytest.raises(gymnasium.error.ResetNeeded, match=r"before calling env\.reset"):
        env.step(np.zeros(6))
    env.reset(seed=0)
    for bad in (np.full(6, 7.0), np.zeros(5), np.array([0.0, 0.0, 0.0, 0.0, 0.0, np.nan])):
        with pytest.raises(gymnasium.error.InvalidAction) as refused:
            env.step(bad)
        assert "invalid: the action is the next joint targets" in str(refused.value)
        assert "\n" not in str(refused.value)
    targets = env.unwrapped.station.joint_targets_rad
    assert env.step(targets)[3] is False
    assert env.step(targets)[3] is True  # truncated at the timeout
    with pytest.raises(gymnasium.error.ResetNeeded) as refused:
        env.step(targets)
    assert str(refused.value) == (
        "Cannot call env.step() after the episode has terminated or truncated; "
        "call env.reset() first"
    )
    with pytest.raises(ValueError, match="unknown reset options seed_offset; valid: trial_index"):
        env.reset(options={"seed_offset": 1})
    env.close()
    with pytest.raises(ValueError, match="unknown bowl 'XL'; valid: TG, PS, PM, PL"):
        make(bowl="XL")
