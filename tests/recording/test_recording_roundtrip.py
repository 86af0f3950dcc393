"""Write episodes with EpisodeWriter, read them back with our reader and with the official
mcap reader and protobuf decoder."""

from __future__ import annotations

import io

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from collector.recording import codecs, contract
from collector.recording import reader as recording_reader
from collector.recording.reader import open_recording
from collector.recording.types import Outcome, SpoonTipPose, quaternion_xyzw
from collector.recording.writer import EpisodeWriter
from collector.sim.scene_config import SceneConfig
from tests.recording_helpers import (
    CAMERA_HZ,
    LOG_TIME_START_NS,
    SCENE,
    camera,
    gradient_rgb,
    ground_truth,
    write_episode,
    writer_config,
)

FRAMES = 70


@pytest.fixture(scope="module")
def recording_path(tmp_path_factory: pytest.TempPathFactory):
    folder = tmp_path_factory.mktemp("recordings")
    return write_episode(folder, frame_indices=range(FRAMES), outcome=Outcome(0.7, 1.0))


def test_the_writer_renames_the_file_only_at_close(tmp_path):
    with EpisodeWriter(writer_config(tmp_path)) as writer:
        writer.write_frame(0, rgb=gradient_rgb(0), **ground_truth(0))
        assert [path.name for path in tmp_path.iterdir()] == ["episode.partial.mcap"]
    assert [path.name for path in tmp_path.iterdir()] == ["episode.mcap"]


def test_every_value_comes_back(recording_path):
    with open_recording(recording_path) as recording:
        assert len(recording) == FRAMES
        for index in (0, 4, 37, FRAMES - 1):
            truth = ground_truth(index)
            np.testing.assert_array_equal(recording.joints(index), truth["joint_positions_rad"])
            assert recording.bowl_box(index) == truth["bowl_box"]
            assert recording.tip_pose(index) == truth["spoon_tip"]
            assert recording.food_state(index) == truth["food_state"]
            rgb = recording.frame_rgb(index)
            assert rgb.shape == (240, 320, 3) and rgb.dtype == np.uint8
            error = np.abs(rgb.astype(int) - gradient_rgb(index).astype(int)).mean()
            assert error < 4.0, f"frame {index} decodes {error:.1f} grey levels off on average"
            assert recording.frame_jpeg(index)[:2] == b"\xff\xd8"


def test_metadata_comes_back(recording_path):
    with open_recording(recording_path) as recording:
        metadata = recording.metadata
        assert SceneConfig.from_dict(recording.scene_config) == SCENE
        assert recording.camera == camera()
        assert metadata.info.camera_hz == CAMERA_HZ and metadata.info.control_hz == 60.0
        assert metadata.info.operator == "expert:test"
        assert metadata.info.format_version == contract.FORMAT_VERSION
        assert metadata.info.start_time_utc[:2] == "20" and "T" in metadata.info.start_time_utc
        assert metadata.outcome == Outcome(0.7, 1.0)
        assert metadata.outcome.effective_score == 1.0
        assert metadata.end_status == contract.END_STATUS_COMPLETED
        assert metadata.recorded_frame_count == FRAMES
        assert metadata.info.ground_truth_topics == codecs.GROUND_TRUTH_TOPICS
        assert not metadata.recovered


def test_the_ground_truth_is_declared_in_table_order_whatever_order_it_is_given(tmp_path):
    topics = (contract.TOPIC_FOOD_STATE, contract.TOPIC_BOWL_BOX)
    path = write_episode(tmp_path, frame_indices=range(2), ground_truth_topics=topics)
    with open_recording(path) as recording:
        declared = (contract.TOPIC_BOWL_BOX, contract.TOPIC_FOOD_STATE)
        assert recording.metadata.info.ground_truth_topics == declared
        assert recording.ground_truth_topics == declared


def test_timestamps_are_exact_simulation_time(recording_path):
    with open_recording(recording_path) as recording:
        times = [recording.timestamp_ns(index) for index in range(len(recording))]
    expected = [LOG_TIME_START_NS + round(index * 1e9 / 30) for index in range(FRAMES)]
    assert times == expected
    assert set(np.diff(times)) == {33_333_333, 33_333_334}


def test_streaming_matches_random_access(recording_path):
    with open_recording(recording_path) as recording:
        streamed = list(recording.iter_frames())
        assert [frame.index for frame in streamed] == list(range(FRAMES))
        for index in (FRAMES - 1, 3, 50, 3):
            frame = recording.frame(index)
            assert frame.jpeg == streamed[index].jpeg
            assert frame.timestamp_ns == streamed[index].timestamp_ns
            assert frame.food_state == streamed[index].food_state


def test_the_official_reader_decodes_every_message(recording_path):
    by_topic: dict[str, list] = {}
    with open(recording_path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.name == contract.SCHEMA_BY_TOPIC[channel.topic]
            assert message.publish_time == message.log_time
            by_topic.setdefault(channel.topic, []).append((message.log_time, decoded))
    assert set(by_topic) == set(contract.SCHEMA_BY_TOPIC)
    frame_times = [log_time for log_time, _ in by_topic[contract.TOPIC_CAMERA_IMAGE]]
    assert np.diff(frame_times).min() == 33_333_333 and np.diff(frame_times).max() == 33_333_334
    for topic in (codec.topic for codec in codecs.FRAME_CODECS):
        assert [log_time for log_time, _ in by_topic[topic]] == frame_times, topic
    image = by_topic[contract.TOPIC_CAMERA_IMAGE][0][1]
    assert image.format == "jpeg" and image.frame_id == contract.CAMERA_FRAME_ID
    assert image.timestamp.ToNanoseconds() == LOG_TIME_START_NS
    joints = by_topic[contract.TOPIC_JOINT_STATES][2][1]
    assert tuple(joint.name for joint in joints.joints) == contract.JOINT_NAMES
    assert joints.joints[5].position == pytest.approx(1.5 + 0.02)
    box = by_topic[contract.TOPIC_BOWL_BOX][0][1]
    assert box.points[0].type == box.points[0].LINE_LOOP and len(box.points[0].points) == 4
    assert box.texts[0].text == contract.BOWL_LABEL
    tip = by_topic[contract.TOPIC_SPOON_TIP][1][1]
    assert tip.frame_id == contract.WORLD_FRAME_ID and tip.pose.position.x == pytest.approx(0.1)
    food = by_topic[contract.TOPIC_FOOD_STATE][3][1]
    assert (food.in_spoon, food.in_bowl, food.spilled, food.elsewhere) == (3, 97, 1, 2)


def test_the_calibration_repeats_once_a_second(recording_path):
    with open(recording_path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        calibrations = [
            (message.log_time, decoded)
            for _, _, message, decoded in reader.iter_decoded_messages(
                topics=[contract.TOPIC_CAMERA_CALIBRATION]
            )
        ]
    frame_indices = [round((t - LOG_TIME_START_NS) * CAMERA_HZ / 1e9) for t, _ in calibrations]
    assert frame_indices == [0, 30, 60]
    calibration = calibrations[0][1]
    assert (calibration.width, calibration.height) == (320, 240)
    assert calibration.distortion_model == "plumb_bob" and list(calibration.D) == [0.0] * 5
    assert list(calibration.K) == [300.5, 0, 159.5, 0, 301.5, 120.0, 0, 0, 1]
    assert list(calibration.P) == [300.5, 0, 159.5, 0, 0, 301.5, 120.0, 0, 0, 0, 1, 0]
    assert calibration.frame_id == contract.CAMERA_FRAME_ID


def test_jpeg_quality_is_configurable(tmp_path):
    low = write_episode(tmp_path, "low", range(5), jpeg_quality=20)
    high = write_episode(tmp_path, "high", range(5), jpeg_quality=95)
    with open_recording(low) as low_recording, open_recording(high) as high_recording:
        assert len(low_recording.frame_jpeg(2)) < len(high_recording.frame_jpeg(2)) / 2


def test_the_writer_refuses_repeated_or_decreasing_indices(tmp_path):
    with EpisodeWriter(writer_config(tmp_path)) as writer:
        writer.write_frame(3, rgb=gradient_rgb(3), **ground_truth(3))
        for bad_index in (3, 2):
            with pytest.raises(ValueError, match="increase strictly"):
                writer.write_frame(bad_index, rgb=gradient_rgb(0), **ground_truth(0))
        with pytest.raises(ValueError, match="240x320x3 uint8"):
            writer.write_frame(4, rgb=gradient_rgb(0, 640, 480), **ground_truth(4))
        writer.write_frame(4, rgb=gradient_rgb(4), **ground_truth(4))
    with open_recording(tmp_path / "episode.mcap") as recording:
        assert len(recording) == 2


def test_the_writer_never_overwrites_a_recording(tmp_path):
    write_episode(tmp_path, frame_indices=range(2))
    with pytest.raises(FileExistsError):
        EpisodeWriter(writer_config(tmp_path))


def test_leaving_the_block_by_an_exception_marks_the_episode_interrupted(tmp_path):
    with pytest.raises(KeyboardInterrupt), EpisodeWriter(writer_config(tmp_path)) as writer:
        writer.write_frame(0, rgb=gradient_rgb(0), **ground_truth(0))
        raise KeyboardInterrupt
    with open_recording(tmp_path / "episode.mcap") as recording:
        assert recording.metadata.end_status == contract.END_STATUS_INTERRUPTED
        assert recording.metadata.outcome is None and len(recording) == 1


def test_frame_indices_out_of_range_raise_index_error(recording_path):
    with open_recording(recording_path) as recording:
        assert recording.timestamp_ns(-1) == recording.timestamp_ns(FRAMES - 1)
        with pytest.raises(IndexError):
            recording.frame(FRAMES)


def test_random_access_reads_a_small_part_of_the_file(tmp_path, monkeypatch):
    path = write_episode(tmp_path, frame_indices=range(300))
    bytes_read = []

    class CountingReader(io.BufferedReader):
        def read(self, size: int | None = -1) -> bytes:
            data = super().read(size)
            bytes_read.append(len(data))
            return data

    monkeypatch.setattr(
        recording_reader,
        "open",
        lambda file, mode: CountingReader(io.FileIO(file, mode)),
        raising=False,
    )
    with recording_reader.open_recording(path) as recording:
        frames = [recording.frame(index) for index in (150, 7, 299)]
    assert [frame.food_state for frame in frames] == [
        ground_truth(i)["food_state"] for i in (150, 7, 299)
    ]
    assert 0 < sum(bytes_read) < path.stat().st_size / 10


def test_a_tip_pose_from_a_rotation_matrix_is_a_scalar_last_quaternion():
    quarter_turn_about_z = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    pose = SpoonTipPose.from_rotation(np.array([0.1, 0.2, 0.3]), quarter_turn_about_z)
    assert pose.position_m == (0.1, 0.2, 0.3)
    assert pose.orientation_xyzw == pytest.approx((0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)))


def test_the_quaternion_of_a_rotation_matches_mujocos_at_every_angle():
    """MuJoCo's own conversion is the oracle, over random rotations and the half turns where
    a trace-based formula divides by zero."""
    import mujoco

    rng = np.random.default_rng(0)
    random_quats = rng.normal(size=(200, 4))
    half_turns = np.array([[0.0, 1, 0, 0], [0.0, 0, 1, 0], [0.0, 0, 0, 1], [0.0, 1, 1, 0]])
    for quat_wxyz in np.vstack([random_quats, half_turns]):
        quat_wxyz /= np.linalg.norm(quat_wxyz)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, quat_wxyz)
        x, y, z, w = quaternion_xyzw(rotation.reshape(3, 3))
        expected = quat_wxyz if quat_wxyz[0] >= 0 else -quat_wxyz
        assert (w, x, y, z) == pytest.approx(tuple(expected), abs=1e-9) or (
            abs(w) < 1e-12 and (w, x, y, z) == pytest.approx(tuple(-expected), abs=1e-9)
        )
