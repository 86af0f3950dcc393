"""The seam holds a second station: a recording replayed as a station, through the real
recorder and the real rollout, with no FeedingSim behind it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from avil_model.evaluation.rollout import Observation, RolloutConfig, run_rollout
from collector.capture.episode_recorder import EpisodeRecorder, RecorderConfig
from collector.recording.reader import open_recording
from collector.recording.types import FoodState, Outcome, SpoonTipPose
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from collector.sim.bowl import rim_height_m
from collector.sim.camera import T_world_optical
from collector.sim.conditions import BOWLS
from collector.station import Station, StationDescription
from tests.recording_helpers import SCENE, gradient_rgb, ground_truth, write_episode, writer_config
from tests.station.replay_station import ReplayStation

FRAMES = 30


def test_a_replayed_recording_re_records_frame_for_frame(tmp_path: Path) -> None:
    source = write_episode(tmp_path, "source", range(FRAMES))
    station = ReplayStation(source)
    assert isinstance(station, Station)
    recorder = EpisodeRecorder(station, RecorderConfig(tmp_path / "copy", "copy", "replay"))
    recorder.after_tick()
    for _ in range((FRAMES - 1) * recorder.ticks_per_frame):
        station.step(station.joint_targets_rad)
        recorder.after_tick()
    copy = recorder.finish()
    station.close()

    assert verify_recording(copy).problems == ()
    with open_recording(source) as original, open_recording(copy) as again:
        assert len(again) == len(original) == FRAMES
        assert again.scene_config == original.scene_config
        assert again.camera == original.camera and again.camera_hz == original.camera_hz
        assert again.metadata.info.control_hz == original.metadata.info.control_hz
        for index in range(FRAMES):
            recorded, rerecorded = original.frame(index), again.frame(index)
            assert rerecorded.timestamp_ns - again.timestamp_ns(0) == (
                recorded.timestamp_ns - original.timestamp_ns(0)
            )
            np.testing.assert_array_equal(
                rerecorded.joint_positions_rad, recorded.joint_positions_rad
            )
            assert rerecorded.bowl_box == recorded.bowl_box  # None on every fifth frame
            assert rerecorded.spoon_tip == recorded.spoon_tip
            assert rerecorded.food_state == recorded.food_state
            # JPEG encoded twice: the same image up to the second encoding's loss, and
            # far from the neighbouring frame's (the gradient moves 3 px a frame).
            difference = np.abs(rerecorded.rgb().astype(int) - recorded.rgb()).mean()
            neighbour = original.frame_rgb(index - 1 if index else 1)
            assert difference < 1.0 < np.abs(rerecorded.rgb().astype(int) - neighbour).mean()
        last = ground_truth(FRAMES - 1)["food_state"]
        assert again.metadata.outcome.score == (1.0 if last.spilled == 0 else 0.7)


def test_a_replayed_recording_without_ground_truth_re_records_without_it(tmp_path: Path) -> None:
    """A station with no ground truth (as a real camera and arm) records camera and joints
    only, and the file verifies."""
    source = write_episode(tmp_path, "source", range(FRAMES), ground_truth_topics=())
    station = ReplayStation(source)
    assert station.ground_truth() is None
    recorder = EpisodeRecorder(station, RecorderConfig(tmp_path / "copy", "copy", "replay"))
    recorder.after_tick()
    for _ in range((FRAMES - 1) * recorder.ticks_per_frame):
        station.step(station.joint_targets_rad)
        recorder.after_tick()
    copy = recorder.finish(Outcome(1.0))
    station.close()

    assert verify_recording(copy).problems == ()
    with open_recording(source) as original, open_recording(copy) as again:
        assert again.ground_truth_topics == ()
        assert len(again) == len(original) == FRAMES
        for index in range(FRAMES):
            np.testing.assert_array_equal(again.joints(index), original.joints(index))
            assert again.frame(index).food_state is None


RIM_M = rim_height_m(BOWLS[SCENE.bowl])


def tip_height_m(index: int) -> float:
    """Above the lift line first (not yet down in the bowl: no lift counts), then down in
    the bowl for frames 10-19, then lifted out from frame 20 on."""
    if index < 10:
        return RIM_M + 0.08
    return RIM_M - 0.01 if index < 20 else RIM_M + 0.08


def food(index: int) -> FoodState:
    return FoodState(in_spoon=index, in_bowl=100 - index, spilled=index // 40, elsewhere=0)


@pytest.fixture
def scoop_recording(tmp_path: Path) -> Path:
    """80 frames of a scoop's tip heights, a food state that counts the frames."""
    with EpisodeWriter(writer_config(tmp_path, "scoop")) as writer:
        for index in range(80):
            writer.write_frame(
                index,
                rgb=gradient_rgb(index),
                joint_positions_rad=np.linspace(-1.0, 1.0, 6) + 0.01 * index,
                bowl_box=None,
                spoon_tip=SpoonTipPose((0.0, 0.5, tip_height_m(index)), (0.0, 0.0, 0.0, 1.0)),
                food_state=food(index),
            )
        return writer.close(None)


class NudgingPolicy:
    """Commands the newest measured joints plus 0.01 rad; notes what it was given."""

    needs_camera = True

    def start(self, station: StationDescription, joint_targets_rad: np.ndarray) -> None:
        self.station, self.start_targets_rad = station, joint_targets_rad
        self.observations: list[Observation] = []
        self.commands: list[np.ndarray] = []

    def act(self, observation: Observation) -> np.ndarray:
        self.observations.append(observation)
        self.commands.append(observation.joint_history_rad[-1] + 0.01)
        return self.commands[-1]


def test_the_rollout_drives_a_replayed_station_and_scores_by_its_ground_truth(
    scoop_recording: Path, tmp_path: Path
) -> None:
    station = ReplayStation(scoop_recording)
    policy = NudgingPolicy()
    strip = tmp_path / "strip.png"
    result = run_rollout(station, policy, RolloutConfig(), strip)

    # Frame f ends with the recorded frame f + 1: down at f = 9, lifted from f = 19, held
    # 45 frames (1.5 s at 30 Hz) at f = 63, when the station shows recorded frame 64.
    assert result.lifted and not result.touched_bowl
    assert len(policy.observations) == 64
    assert result.duration_s == pytest.approx(64 / 30)
    assert (result.in_spoon, result.in_bowl, result.spilled) == (64, 36, 1)
    assert result.score == 0.7  # acquired, one piece spilled
    assert strip.stat().st_size > 1000

    with open_recording(scoop_recording) as recording:
        described = policy.station
        assert described.camera == recording.camera
        assert (described.camera_hz, described.control_hz) == (30.0, 60.0)
        np.testing.assert_array_equal(described.T_world_cam, T_world_optical(SCENE.camera))
        np.testing.assert_array_equal(policy.start_targets_rad, recording.joints(0))
        for frame in (0, 3, 40):
            observation = policy.observations[frame]
            assert observation.frame_index == frame
            np.testing.assert_array_equal(observation.rgb, recording.frame_rgb(frame))
            expected = [recording.joints(max(index, 0)) for index in range(frame - 3, frame + 1)]
            np.testing.assert_array_equal(observation.joint_history_rad, expected)
    # The commands reached the station, interpolated over each frame's two control ticks.
    sent = station.sent_targets_rad
    assert len(sent) == 2 * 64
    np.testing.assert_allclose(sent[1::2], policy.commands, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sent[2], (policy.commands[0] + policy.commands[1]) / 2)
    station.close()


def test_the_rollout_refuses_another_camera_rate_and_a_station_without_ground_truth(
    scoop_recording: Path,
) -> None:
    station = ReplayStation(scoop_recording)
    with pytest.raises(ValueError, match="at 15 Hz; the station's camera runs at 30 Hz"):
        run_rollout(station, NudgingPolicy(), RolloutConfig(camera_hz=15.0))
    station.ground_truth = lambda: None  # as a real camera and arm would have it
    with pytest.raises(ValueError, match="by the station's ground truth; it has none"):
        run_rollout(station, NudgingPolicy())
    station.close()
