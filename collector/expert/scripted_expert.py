"""The scripted expert: a headless demonstrator that scoops like a person, and records it.

The expert knows the bowl's true pose (the scene's jittered `bowl_xy_m`) and scoops with
`collector.expert.scoop`: approach above the bowl, enter tip-down, drag through the food along
the floor, tilt the cup up, lift and hold. It drives the arm through the same `SpoonIK`
and records through the same `EpisodeRecorder` as a human demonstration.

Every episode is different: its seed draws the scoop's pitches, drag line, heading,
clearances and per-segment durations (hence speeds) from `ScoopRanges`, and a smooth hand
tremor. The ranges are ones that still acquire food on every bowl and food.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from collector.capture.episode_recorder import EpisodeRecorder, RecorderConfig
from collector.expert.scoop import ScoopParams, run_scoop
from collector.recording.contract import DEFAULT_CAMERA_HZ, STILL_START_S
from collector.recording.types import FoodState, Outcome
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation

EXPERT_OPERATOR = "expert:scripted"


@dataclass(frozen=True)
class ScoopRanges:
    """Uniform (low, high) range of each `ScoopParams` field the expert varies; the field
    names are ScoopParams' own, so are the units."""

    entry_pitch_rad: tuple[float, float] = (np.deg2rad(37.0), np.deg2rad(45.0))
    drag_end_pitch_rad: tuple[float, float] = (np.deg2rad(9.0), np.deg2rad(15.0))
    lift_pitch_rad: tuple[float, float] = (np.deg2rad(-15.0), np.deg2rad(-9.0))
    approach_height_above_rim_m: tuple[float, float] = (0.045, 0.075)
    floor_clearance_m: tuple[float, float] = (-0.004, -0.002)
    wall_margin_m: tuple[float, float] = (0.003, 0.007)
    lift_height_above_rim_m: tuple[float, float] = (0.085, 0.115)
    lateral_offset_m: tuple[float, float] = (-0.008, 0.008)
    heading_offset_rad: tuple[float, float] = (np.deg2rad(-10.0), np.deg2rad(10.0))
    approach_s: tuple[float, float] = (1.6, 2.4)
    descend_s: tuple[float, float] = (0.8, 1.2)
    drag_s: tuple[float, float] = (1.3, 1.9)
    tilt_s: tuple[float, float] = (0.5, 0.7)
    lift_s: tuple[float, float] = (1.2, 1.6)
    tremor_amplitude_m: tuple[float, float] = (0.0005, 0.0015)


@dataclass(frozen=True)
class ExpertConfig:
    """How the expert's episodes go, besides the scene."""

    still_s: float = STILL_START_S  # the arm waits at the start pose, recorded, before moving
    hold_s: float = 2.0  # spoon held still above the bowl before the score is taken
    # Std of white pushes on the servos per control tick, rad: the expert corrects them, so
    # the demos show how to get back on the path (DART: Laskey et al. 2017). A policy
    # trained on unpushed demos drifts off the path and never comes back.
    push_rad: float = 0.04
    ranges: ScoopRanges = dataclasses.field(default_factory=ScoopRanges)
    camera_hz: float = DEFAULT_CAMERA_HZ  # must divide the scene's control rate
    operator: str = EXPERT_OPERATOR

    def __post_init__(self) -> None:
        if self.still_s < 0 or self.hold_s < 0 or self.push_rad < 0:
            raise ValueError("still_s, hold_s and push_rad must be >= 0")


@dataclass(frozen=True)
class ExpertEpisode:
    """One recorded expert episode and how it went."""

    path: Path  # the finished recording
    scene_config: SceneConfig
    params: ScoopParams
    outcome: Outcome  # the automatic score after the hold
    food_state: FoodState  # after the hold
    frame_count: int


def sample_scoop_params(seed: int, ranges: ScoopRanges, hold_s: float) -> ScoopParams:
    """The scoop of episode `seed`: every ranged field drawn uniformly, the same for the
    same seed."""
    rng = np.random.default_rng(seed)
    drawn = {
        field.name: float(rng.uniform(*getattr(ranges, field.name)))
        for field in dataclasses.fields(ranges)
    }
    return ScoopParams(
        **drawn, hold_s=hold_s, tremor_seed=int(rng.integers(np.iinfo(np.int32).max))
    )


def record_expert_episode(
    scene_config: SceneConfig,
    folder: Path,
    name: str,
    config: ExpertConfig | None = None,
    ik: SpoonIK | None = None,
) -> ExpertEpisode:
    """Build the scene as a `SimStation`, record a still start, the scoop and the hold into
    `folder/name.mcap`, and finish with the automatic score of the station's ground truth.
    The episode's variation comes from `scene_config.seed`. Pass `ik` to reuse one solver
    across episodes (same robot MJCF). On any error the partial file is deleted."""
    config = config or ExpertConfig()
    ik = ik or SpoonIK(scene_config.robot_mjcf)
    params = dataclasses.replace(
        sample_scoop_params(scene_config.seed, config.ranges, config.hold_s),
        push_rad=config.push_rad,
    )
    scene = build_scene(scene_config)
    with SimStation(FeedingSim(scene), config.camera_hz) as station:
        recorder = EpisodeRecorder(
            station, RecorderConfig(folder=folder, name=name, operator=config.operator)
        )
        try:
            recorder.after_tick()
            for _ in range(round(config.still_s * station.control_hz)):
                station.step(station.joint_targets_rad)
                recorder.after_tick()
            run_scoop(station, scene, ik, params, on_tick=recorder.after_tick)
            truth = station.ground_truth()
            outcome = Outcome(truth.success_score)
            path = recorder.finish(outcome)
        except BaseException:
            recorder.discard()
            raise
    return ExpertEpisode(
        path=path,
        scene_config=scene_config,
        params=params,
        outcome=outcome,
        food_state=truth.food_state,
        frame_count=recorder.frames_written,
    )
