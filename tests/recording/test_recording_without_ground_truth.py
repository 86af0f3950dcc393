"""Recordings without ground truth, as a real camera and arm record them: camera images and
joint states only. Every layer that reads recordings accepts them: the reader, verify,
recovery, the catalog and `avil-recordings`, the labeler and training."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from avil_model.config import ConditionFilter
from avil_model.data.episodes import labeler_source, load_episodes
from avil_model.training.train import train
from collector.recording import cli as recordings_cli
from collector.recording import codecs, contract
from collector.recording.catalog import list_recordings
from collector.recording.reader import open_recording
from collector.recording.recovery import recover_partial
from collector.recording.types import BoxPx, RecordingError
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from labeler.masks import frame_masks
from tests.labeler_helpers import box, labeler_client, save_body
from tests.model_helpers import TINY_NETWORK, bowl_box, tiny_config, write_labeled_recordings
from tests.recording_helpers import (
    CAMERA_HZ,
    LOG_TIME_START_NS,
    camera,
    frame_values,
    gradient_rgb,
    ground_truth,
    write_episode,
    write_raw_mcap,
    writer_config,
)

FRAMES = 40
STATION_SCENE = {
    contract.SCENE_KEY_BOWL: "TG",
    contract.SCENE_KEY_FOOD: "granular",
    contract.SCENE_KEY_POSITION: "P1",
}  # what an operator types in; a real station has no SceneConfig
REQUIRED_FRAME_TOPICS = (contract.TOPIC_CAMERA_IMAGE, contract.TOPIC_JOINT_STATES)


def write_station_episode(folder: Path, name: str = "real", frames: int = FRAMES) -> Path:
    """A closed recording written the way a real camera and arm write one."""
    config = writer_config(folder, name, scene_config=STATION_SCENE, ground_truth_topics=())
    with EpisodeWriter(config) as writer:
        for index in range(frames):
            joints = ground_truth(index)["joint_positions_rad"]
            writer.write_frame(index, rgb=gradient_rgb(index), joint_positions_rad=joints)
        return writer.close()


@pytest.fixture(scope="module")
def station_recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_station_episode(tmp_path_factory.mktemp("station"))


def test_the_file_has_only_the_required_topics(station_recording: Path) -> None:
    by_topic: dict[str, list[int]] = {}
    with open(station_recording, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, message, _decoded in reader.iter_decoded_messages():
            assert schema.name == contract.SCHEMA_BY_TOPIC[channel.topic]
            by_topic.setdefault(channel.topic, []).append(message.log_time)
        channels = {channel.topic for channel in reader.get_summary().channels.values()}
    assert channels == set(by_topic) == set(codecs.REQUIRED_TOPICS)
    frame_times = [contract.frame_log_time_ns(LOG_TIME_START_NS, i, CAMERA_HZ) for i in range(40)]
    for topic in REQUIRED_FRAME_TOPICS:
        assert by_topic[topic] == frame_times, topic


def test_random_access_and_streaming_read_it(station_recording: Path) -> None:
    with open_recording(station_recording) as recording:
        assert recording.ground_truth_topics == ()
        assert len(recording) == FRAMES
        streamed = list(recording.iter_frames())
        assert [frame.index for frame in streamed] == list(range(FRAMES))
        for index in (FRAMES - 1, 0, 17):
            frame = recording.frame(index)
            assert frame.jpeg == streamed[index].jpeg
            expected_rad = ground_truth(index)["joint_positions_rad"]
            np.testing.assert_array_equal(frame.joint_positions_rad, expected_rad)
            np.testing.assert_array_equal(streamed[index].joint_positions_rad, expected_rad)
            error = np.abs(frame.rgb().astype(int) - gradient_rgb(index).astype(int)).mean()
            assert error < 4.0
            for value in (frame, streamed[index]):
                assert (value.bowl_box, value.spoon_tip, value.food_state) == (None, None, None)


def test_asking_for_absent_ground_truth_is_an_error_not_a_missing_box(
    station_recording: Path, tmp_path: Path
) -> None:
    with open_recording(station_recording) as recording:
        with pytest.raises(RecordingError, match=f"has no {contract.TOPIC_BOWL_BOX} topic"):
            recording.bowl_box(3)
        with pytest.raises(RecordingError, match=f"has no {contract.TOPIC_SPOON_TIP} topic"):
            recording.tip_pose(3)
        with pytest.raises(RecordingError, match=f"has no {contract.TOPIC_FOOD_STATE} topic"):
            recording.food_state(3)
    with open_recording(write_episode(tmp_path, frame_indices=range(5))) as simulated:
        assert simulated.bowl_box(4) is None  # out of view on that frame, the topic is there
        assert simulated.bowl_box(3) == ground_truth(3)["bowl_box"]


def test_some_ground_truth_is_carried_and_read_back(tmp_path: Path) -> None:
    declared = (contract.TOPIC_BOWL_BOX,)
    path = write_episode(tmp_path, frame_indices=range(10), ground_truth_topics=declared)
    assert verify_recording(path).problems == ()
    with open_recording(path) as recording:
        assert recording.ground_truth_topics == declared
        assert [recording.bowl_box(i) for i in range(10)] == [
            ground_truth(i)["bowl_box"] for i in range(10)
        ]
        frame = recording.frame(2)
        assert frame.spoon_tip is None and frame.food_state is None
        with pytest.raises(RecordingError, match=contract.TOPIC_SPOON_TIP):
            recording.tip_pose(2)


def test_it_verifies(station_recording: Path) -> None:
    report = verify_recording(station_recording)
    assert report.problems == () and report.frame_count == FRAMES


def test_a_frame_lacking_a_declared_topic_fails_verify(tmp_path: Path) -> None:
    topics = (*codecs.REQUIRED_TOPICS, contract.TOPIC_SPOON_TIP)
    path = write_raw_mcap(tmp_path / "whole.mcap", 6, topics=topics)
    assert verify_recording(path).problems == ()
    skip = frozenset({(contract.TOPIC_SPOON_TIP, 2)})
    path = write_raw_mcap(tmp_path / "unpaired.mcap", 6, topics=topics, skip=skip)
    [problem] = verify_recording(path).problems
    assert problem.startswith(f"unpaired topics: {contract.TOPIC_SPOON_TIP} has 5 messages for 6")


def test_a_file_lacking_a_required_topic_fails_verify(tmp_path: Path) -> None:
    without_joints = tuple(t for t in codecs.REQUIRED_TOPICS if t != contract.TOPIC_JOINT_STATES)
    path = write_raw_mcap(tmp_path / "no_joints.mcap", 4, topics=without_joints)
    [problem] = verify_recording(path).problems
    assert problem == f"lacks the required topics {contract.TOPIC_JOINT_STATES}"


def test_the_partial_file_of_a_crashed_station_is_recovered(tmp_path: Path) -> None:
    live = tmp_path / "live"
    config = writer_config(live, "real", scene_config=STATION_SCENE, ground_truth_topics=())
    with EpisodeWriter(config) as writer:
        for index in range(60):
            joints = ground_truth(index)["joint_positions_rad"]
            writer.write_frame(index, rgb=gradient_rgb(index), joint_positions_rad=joints)
        cut = writer.partial_path.read_bytes()
    partial = contract.partial_path(tmp_path, "real")
    partial.write_bytes(cut[: len(cut) * 3 // 4])

    result = recover_partial(partial)

    assert result.recording_path == contract.recording_path(tmp_path, "real")
    assert 0 < result.frames_recovered < 60
    assert verify_recording(result.recording_path).problems == ()
    with open_recording(result.recording_path) as recording:
        assert recording.metadata.recovered and recording.ground_truth_topics == ()
        last = len(recording) - 1
        expected_rad = ground_truth(last)["joint_positions_rad"]
        np.testing.assert_array_equal(recording.joints(last), expected_rad)


def test_catalog_and_cli_list_and_show_it(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    write_station_episode(tmp_path, frames=30)
    [listing] = list_recordings(tmp_path)
    assert listing.problem is None and listing.frame_count == 30
    assert (listing.bowl, listing.food, listing.position) == ("TG", "granular", "P1")

    assert recordings_cli.main(["list", str(tmp_path)]) == 0
    [line] = capsys.readouterr().out.splitlines()[1:-1]
    assert line.split() == ["real.mcap", "TG", "granular", "P1", "30", "1.0", "unscored"]
    assert recordings_cli.main(["show", str(tmp_path / "real.mcap")]) == 0
    out = capsys.readouterr().out
    assert "ground truth: none" in out
    assert f"  {contract.TOPIC_JOINT_STATES}: 30" in out
    assert "/ground_truth/" not in out
    assert recordings_cli.main(["verify", str(tmp_path / "real.mcap")]) == 0


def test_the_labeler_lists_serves_and_saves_it(tmp_path: Path) -> None:
    path = write_station_episode(tmp_path, frames=20)
    url = "/api/recordings/real.mcap"
    with labeler_client(tmp_path, preannotate_on_open=True) as client:
        [entry] = client.get("/api/recordings").json()["recordings"]
        assert (entry["name"], entry["problem"], entry["frame_count"]) == ("real.mcap", None, 20)
        served = client.get(f"{url}/frames/7.jpg")
        assert served.status_code == 200 and served.headers["content-type"] == "image/jpeg"
        with open_recording(path) as recording:
            assert served.content == recording.frame_jpeg(7)

        preannotated = client.post(f"{url}/preannotate", json={})
        assert preannotated.status_code == 200 and preannotated.json()["frames_changed"] == 0

        saved = client.put(f"{url}/frames/7", json=save_body([box(30, 40, 90, 120)], 0, True))
        assert saved.status_code == 200, saved.text
        frames = client.get(f"{url}/annotations").json()["frames"]
        assert list(frames) == ["7"] and frames["7"]["verified"]
    mask = frame_masks(tmp_path, path, verified_only=True)[7]
    assert mask.shape == (240, 320) and mask.sum() == 60 * 80 and mask[40:120, 30:90].all()


def test_training_runs_on_it_with_labels_from_the_labeler(tmp_path: Path) -> None:
    recordings = tmp_path / "recordings"
    write_labeled_recordings(recordings, episodes=4, frames=12, ground_truth=False)
    with open_recording(recordings / "ep000.mcap") as recording:
        assert recording.ground_truth_topics == ()

    episodes = load_episodes(
        recordings, TINY_NETWORK, ConditionFilter(), labeler_source(True)
    ).episodes
    assert [sorted(episode.masks) for episode in episodes] == [list(range(12))] * 4
    box_px = bowl_box(0)
    expected_norm = [box_px.x_min / 64, box_px.y_min / 48, box_px.x_max / 64, box_px.y_max / 48]
    np.testing.assert_allclose(episodes[0].boxes_norm[5][0], expected_norm, rtol=1e-6)

    result = train(tiny_config(recordings, tmp_path / "run"))

    assert result.checkpoint is not None and (result.checkpoint / "model.safetensors").is_file()
    assert [row["stage"] for row in result.rows].count(2) == 4  # stage 2's epochs 0..3 ran
    assert result.quality.frames == 12  # the held-out episode's hand-labeled frames


def test_undeclared_or_missing_ground_truth_is_a_one_line_value_error(tmp_path: Path) -> None:
    station = writer_config(tmp_path, "real", ground_truth_topics=())
    only_box = writer_config(tmp_path, "box", ground_truth_topics=(contract.TOPIC_BOWL_BOX,))
    joints = ground_truth(0)["joint_positions_rad"]
    with EpisodeWriter(station) as writer:
        undeclared = r"got bowl_box, which the recording does not declare \(its ground truth: none"
        with pytest.raises(ValueError, match=undeclared) as error_info:
            writer.write_frame(0, rgb=gradient_rgb(0), joint_positions_rad=joints, bowl_box=None)
        assert str(error_info.value).startswith(f"{writer.partial_path}: ")
        assert "\n" not in str(error_info.value)
        with pytest.raises(ValueError, match=r"got bowl_box, food_state, spoon_tip, which"):
            writer.write_frame(0, rgb=gradient_rgb(0), **frame_values(0))
        writer.write_frame(0, rgb=gradient_rgb(0), joint_positions_rad=joints)
    with EpisodeWriter(only_box) as writer:
        with pytest.raises(ValueError, match="lacks bowl_box, which the recording declares"):
            writer.write_frame(0, rgb=gradient_rgb(0), joint_positions_rad=joints)
        with pytest.raises(TypeError, match="bowl_box must be BoxPx or None, got tuple"):
            writer.write_frame(
                0, rgb=gradient_rgb(0), joint_positions_rad=joints, bowl_box=(1, 2, 3, 4)
            )
        box_px = BoxPx(1.0, 2.0, 30.0, 40.0)
        writer.write_frame(0, rgb=gradient_rgb(0), joint_positions_rad=joints, bowl_box=box_px)
    for path in (tmp_path / "real.mcap", tmp_path / "box.mcap"):
        with open_recording(path) as recording:
            assert len(recording) == 1
    with pytest.raises(ValueError, match=f"ground_truth_topics: {contract.TOPIC_CAMERA_IMAGE}"):
        EpisodeWriter(
            writer_config(tmp_path, "bad", ground_truth_topics=(contract.TOPIC_CAMERA_IMAGE,))
        )
    assert not list(tmp_path.glob("bad*"))


def test_a_file_written_before_ground_truth_became_optional_reads_as_before(
    tmp_path: Path,
) -> None:
    """`data/format1_all_topics.mcap` was written by the writer of commit 491f0fc, before
    this table of topics: `write_episode(folder, "format1_all_topics", range(6),
    outcome=Outcome(0.7), camera=camera(32, 24), calibration_period_s=0.1)`. Every value
    reads back as written, and today's writer writes the same messages from the same input
    (the JPEG bytes aside: they are the installed OpenCV's)."""
    old = Path(__file__).parent / "data" / "format1_all_topics.mcap"
    small = camera(32, 24)
    with open_recording(old) as recording:
        assert recording.metadata.info.format_version == contract.FORMAT_VERSION == 1
        assert recording.ground_truth_topics == codecs.GROUND_TRUTH_TOPICS
        assert len(recording) == 6 and recording.camera == small
        for frame in recording.iter_frames():
            truth = ground_truth(frame.index)
            np.testing.assert_array_equal(frame.joint_positions_rad, truth["joint_positions_rad"])
            assert (frame.bowl_box, frame.spoon_tip, frame.food_state) == (
                truth["bowl_box"],
                truth["spoon_tip"],
                truth["food_state"],
            )
            assert recording.bowl_box(frame.index) == truth["bowl_box"]
            error = np.abs(frame.rgb().astype(int) - gradient_rgb(frame.index, 32, 24)).mean()
            assert error < 4.0
    assert verify_recording(old).problems == ()

    new = write_episode(tmp_path, "today", range(6), camera=small, calibration_period_s=0.1)
    assert _messages_by_topic(new) == _messages_by_topic(old)


def _messages_by_topic(path: Path) -> dict[str, list[tuple[int, int, int, bytes]]]:
    """(log time, publish time, sequence, data) of every message, by topic, through the mcap
    reader; an image's data is its decoded-once timestamp and format instead."""
    by_topic: dict[str, list[tuple[int, int, int, bytes]]] = {}
    with open(path, "rb") as stream:
        for _schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            data = message.data
            if channel.topic == contract.TOPIC_CAMERA_IMAGE:
                image = codecs.CAMERA_IMAGE.message_class.FromString(data)
                data = image.timestamp.SerializeToString() + image.format.encode()
            entry = (message.log_time, message.publish_time, message.sequence, data)
            by_topic.setdefault(channel.topic, []).append(entry)
    return by_topic
