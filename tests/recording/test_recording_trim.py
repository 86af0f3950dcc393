"""`trim_recording` and `avil-recordings trim` on real MCAP files, read back by the recording
reader, verified by `verify_recording` (the official mcap protobuf reader) and by mcap's own
reader."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.reader import make_reader

from avil_model.config import NetworkConfig
from collector.recording import cli as recordings_cli
from collector.recording import contract
from collector.recording.reader import open_recording
from collector.recording.recovery import recover_partial
from collector.recording.trim import trim_recording
from collector.recording.types import Outcome, RecordingError
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from tests.recording_helpers import frame_values, gradient_rgb, write_episode, writer_config

FRAMES = 75  # 2.5 s at 30 Hz: calibrations at frames 0, 30 and 60


@pytest.fixture
def episode(tmp_path: Path) -> Path:
    return write_episode(tmp_path, "episode", range(FRAMES), outcome=Outcome(0.7))


def frames_of(path: Path) -> list[tuple[int, int, bytes, tuple[float, ...]]]:
    with open_recording(path) as recording:
        return [
            (
                recording.frame_number(frame.index),
                frame.timestamp_ns,
                frame.jpeg,
                tuple(frame.joint_positions_rad),
            )
            for frame in recording.iter_frames()
        ]


def test_trim_keeps_the_frames_byte_for_byte_at_their_exact_times(episode: Path) -> None:
    before = frames_of(episode)
    result = trim_recording(episode, 40, 70)
    assert (result.path, result.frames_kept) == (episode, 31)
    report = verify_recording(episode)
    assert report.ok, report.problems
    assert frames_of(episode) == before[40:71]  # frame numbers, times, JPEG bytes, joints
    with open_recording(episode) as trimmed:
        assert trimmed.metadata.recorded_frame_count == 31
        assert trimmed.metadata.outcome == Outcome(0.7)
        assert trimmed.metadata.end_status == contract.END_STATUS_COMPLETED
        assert trimmed.bowl_box(0) == frame_values(40)["bowl_box"]
        assert trimmed.timestamp_ns(1) - trimmed.timestamp_ns(0) == pytest.approx(1e9 / 30, abs=1)
    with open(episode, "rb") as stream:  # the third-party reader sees the calibrations
        calibrations = [
            message.log_time
            for _, _, message in make_reader(stream).iter_messages(
                topics=[contract.TOPIC_CAMERA_CALIBRATION]
            )
        ]
    assert calibrations == [before[40][1], before[60][1]]  # one made at the first frame kept
    assert not list(episode.parent.glob(f"*{contract.TRIM_TEMP_SUFFIX}"))


def test_trim_sets_a_new_outcome_and_writes_elsewhere_when_asked(episode: Path) -> None:
    original = episode.read_bytes()
    output = episode.with_name("kept.mcap")
    trim_recording(episode, 0, 5, output=output, outcome=Outcome(0.7, 1.0))
    assert episode.read_bytes() == original
    assert verify_recording(output).ok
    with open_recording(output) as trimmed:
        assert len(trimmed) == contract.MIN_EPISODE_FRAMES
        assert trimmed.metadata.outcome == Outcome(0.7, 1.0)
    with pytest.raises(FileExistsError, match=r"kept\.mcap: exists already"):
        trim_recording(episode, 0, 10, output=output)


def test_a_trim_never_modifies_the_saved_file_in_place(episode: Path) -> None:
    original = episode.read_bytes()
    inode = episode.stat().st_ino
    with open(episode, "rb") as held:  # a reader that has the old file open keeps reading it
        trim_recording(episode, 10, 30)
        assert held.read() == original
    assert episode.stat().st_ino != inode  # a new file renamed over the old name


@pytest.mark.parametrize(
    ("first", "last", "complaint"),
    [
        (
            10,
            14,
            f"frames 10 to 14 keep 5; a recording keeps at least {contract.MIN_EPISODE_FRAMES}",
        ),
        (-1, 20, "frames -1 to 20 are not within its frames 0 to 74"),
        (30, 75, "frames 30 to 75 are not within its frames 0 to 74"),
        (40, 30, "frames 40 to 30 are not within its frames 0 to 74 (first <= last)"),
    ],
)
def test_bad_frames_are_refused_and_leave_the_file(
    episode: Path, first: int, last: int, complaint: str
) -> None:
    original = episode.read_bytes()
    with pytest.raises(ValueError) as raised:
        trim_recording(episode, first, last)
    message = str(raised.value)
    assert message.startswith(f"{episode}: {complaint}") and "\n" not in message
    assert episode.read_bytes() == original
    assert sorted(path.name for path in episode.parent.iterdir()) == ["episode.mcap"]


def test_partial_and_recovered_files_are_not_trimmed(tmp_path: Path) -> None:
    with EpisodeWriter(writer_config(tmp_path, "crashed")) as writer:
        for index in range(40):
            writer.write_frame(index, rgb=gradient_rgb(index), **frame_values(index))
        partial_bytes = writer.partial_path.read_bytes()
    folder = tmp_path / "crash"
    folder.mkdir()
    partial = contract.partial_path(folder, "crashed")
    partial.write_bytes(partial_bytes)
    with pytest.raises(RecordingError, match="avil-recordings recover"):
        trim_recording(partial, 0, 10, output=folder / "out.mcap")
    recovered = recover_partial(partial).recording_path
    assert recovered is not None
    with pytest.raises(RecordingError, match="is a recovered file"):
        trim_recording(recovered, 0, 10)


def test_the_minimum_covers_one_training_sample() -> None:
    """The recording layer does not import the model; its minimum must not fall behind the
    model's default history and future."""
    network = NetworkConfig()
    assert network.history_steps + network.future_steps <= contract.MIN_EPISODE_FRAMES


def test_cli_trims_and_reports_bad_input_in_one_line(
    episode: Path, capsys: pytest.CaptureFixture
) -> None:
    command = ["trim", str(episode), "--start-frame", "5", "--end-frame", "64"]
    assert recordings_cli.main(command) == 0
    assert capsys.readouterr().out == (
        f"{episode}: frames 5 to 64 of episode.mcap kept (60 frames)\n"
    )
    assert recordings_cli.main(["verify", str(episode)]) == 0
    capsys.readouterr()
    too_few = ["trim", str(episode), "--start-frame", "0", "--end-frame", "2"]
    assert recordings_cli.main(too_few) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and error.startswith("avil-recordings: error: ")
    assert "keep 3; a recording keeps at least" in error
    missing = [
        "trim",
        str(episode.with_name("none.mcap")),
        "--start-frame",
        "0",
        "--end-frame",
        "9",
    ]
    assert recordings_cli.main(missing) == 2
    assert "none.mcap" in capsys.readouterr().err
    elsewhere = [
        *command[:3],
        "0",
        "--end-frame",
        "20",
        "--output",
        str(episode.parent / "no-folder" / "out.mcap"),
    ]
    assert recordings_cli.main(elsewhere) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "no-folder" in error
    assert verify_recording(episode).ok
