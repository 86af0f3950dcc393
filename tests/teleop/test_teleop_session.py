"""The teleop session and CLI without a browser: episodes through their states, real files."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from collector.recording import contract
from collector.recording.catalog import list_recordings
from collector.recording.metadata import FrameRange, RecoveryInfo
from collector.recording.reader import open_recording
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from collector.sim.condition_file import load_conditions
from collector.sim.scene_config import SceneConfig
from collector.teleop.cli import main
from collector.teleop.gui import Action, catalog_markdown, status_markdown
from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import EpisodeState, SessionConfig, TeleopSession
from tests.conditions_helpers import EXAMPLE_CONDITIONS_FILE
from tests.recording_helpers import gradient_rgb, ground_truth, writer_config
from tests.teleop_browser_helpers import wait_for

SCENE = SceneConfig(food_pieces=10)


@pytest.fixture
def session(tmp_path: Path) -> TeleopSession:
    return TeleopSession(SessionConfig(folder=tmp_path, operator="tester"), SCENE)


def record_ticks(session: TeleopSession, ticks: int) -> None:
    pos_m, rot = session.controller.goal_pose
    session.controller.set_goal_pose(pos_m + np.array([0.0, 0.0, -0.05]), rot)
    for _ in range(ticks):
        session.tick()


def test_start_stop_save_writes_a_valid_scored_episode(session: TeleopSession) -> None:
    partial = session.start()
    assert session.state is EpisodeState.RECORDING and partial.exists()
    record_ticks(session, 60)
    shown = session.recorded_frame_rgb
    assert shown is not None and shown.shape == (240, 320, 3) and shown.std() > 10
    score = session.stop()
    assert session.recorded_frame_rgb is None
    record_ticks(session, 30)  # the arm may move on in review; nothing more is recorded
    path = session.save(score_override=0.7)
    assert session.state is EpisodeState.IDLE and not partial.exists()
    assert verify_recording(path).ok
    with open_recording(path) as recording:
        assert len(recording) == 31  # frame 0 and one every two 60 Hz ticks for 1 s
        assert recording.metadata.outcome.score == score
        assert recording.metadata.outcome.score_override == 0.7
        tip_drop_m = recording.tip_pose(0).position_m[2] - recording.tip_pose(30).position_m[2]
        assert tip_drop_m > 0.03


def test_discard_and_rerecord_leave_only_the_kept_episode(session: TeleopSession) -> None:
    session.start()
    record_ticks(session, 10)
    session.discard()
    assert list(session.config.folder.iterdir()) == []
    session.start()
    record_ticks(session, 10)
    session.stop()
    session.rerecord()
    record_ticks(session, 10)
    session.stop()
    kept = session.save()
    assert [path.name for path in session.config.folder.iterdir()] == [kept.name]


def test_reset_is_refused_while_recording_and_rebuilds_on_new_conditions(
    session: TeleopSession,
) -> None:
    session.start()
    with pytest.raises(RuntimeError, match="cannot reset the scene while recording"):
        session.reset()
    session.discard()
    scene_before = session.scene
    session.reset(dataclasses.replace(SCENE, bowl="PS", position="P3"))
    assert session.scene is not scene_before and session.scene_config.bowl == "PS"
    assert session.controller.station is session.station


def test_starting_resets_the_arm_to_the_start_pose(session: TeleopSession) -> None:
    record_ticks(session, 60)
    moved = session.station.joint_targets_rad
    session.start()
    assert not np.allclose(session.station.joint_targets_rad, moved)
    assert session.station.time_s == 0.0
    session.discard()


def test_status_and_catalog_texts(session: TeleopSession) -> None:
    session.start()
    record_ticks(session, 4)
    session.stop()
    session.save()
    catalog = catalog_markdown(list_recordings(session.config.folder))
    assert "**1 episodes**" in catalog and "| TG | granular | P1 | 1 |" in catalog
    listing = list_recordings(session.config.folder)[0]
    lost = RecoveryInfo("ep.partial.mcap", "2026-12-16T00:00:00Z", (FrameRange(140, 146),))
    recovered = catalog_markdown([dataclasses.replace(listing, recovery=lost)])
    assert f"- {listing.path.name}: recovered, 7 frames lost (140-146)" in recovered
    assert "Falling behind" in status_markdown("recording", 1.0, 30, 0.5, None, "")
    assert "Falling behind" not in status_markdown("recording", 1.0, 30, 1.0, None, "")


def test_cli_refuses_a_remote_host_without_the_flag(capsys: pytest.CaptureFixture) -> None:
    assert main(["--host", "0.0.0.0"]) == 2
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0 and "--allow-remote" in error


@pytest.mark.parametrize(
    ("options", "complaint"),
    [
        (["--bowl", "soup"], "unknown bowl 'soup'; valid: TG, PS, PM, PL\n"),
        (
            ["--conditions", str(EXAMPLE_CONDITIONS_FILE), "--bowl", "soup"],
            "unknown bowl 'soup'; valid: TG, PS, PM, PL, soup_bowl\n",
        ),
        (
            ["--conditions", str(EXAMPLE_CONDITIONS_FILE), "--position", "P4"],
            "unknown position 'P4'; valid: P1, P2, P3, near_left, far_right\n",
        ),
        (
            ["--conditions", str(EXAMPLE_CONDITIONS_FILE), "--distractor-set", "cutlery"],
            "unknown distractor set 'cutlery'; valid: paper, breakfast\n",
        ),
    ],
)
def test_cli_names_outside_the_condition_set_list_the_valid_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture, options: list[str], complaint: str
) -> None:
    assert main([str(tmp_path), *options]) == 2
    error = capsys.readouterr().err
    assert error.startswith("avil-collect: error: ") and error.endswith(complaint)
    assert error.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_cli_bad_conditions_file_is_one_line_naming_file_and_field(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    bad = tmp_path / "lab.toml"
    bad.write_text(EXAMPLE_CONDITIONS_FILE.read_text().replace("depth_m = 0.05", "depth_m = 1"))
    assert main([str(tmp_path / "recordings"), "--conditions", str(bad)]) == 2
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0
    assert f"{bad}: bowls.soup_bowl.depth_m: must be a number in [0.02, 0.12], got 1" in error


def test_cli_bad_recordings_folder_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("x")
    assert main([str(not_a_folder)]) == 2
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0 and str(not_a_folder) in error


def test_server_recovers_partial_files_on_start(tmp_path: Path) -> None:
    live = tmp_path / "live"
    with EpisodeWriter(writer_config(live)) as writer:
        for index in range(20):
            writer.write_frame(index, rgb=gradient_rgb(index), **ground_truth(index))
        crashed_bytes = writer.partial_path.read_bytes()
    folder = tmp_path / "recordings"
    folder.mkdir()
    contract.partial_path(folder, "crashed").write_bytes(crashed_bytes)
    config = TeleopServerConfig(session=SessionConfig(folder=folder), scene=SCENE, port=0)
    server = TeleopServer(config)
    try:
        [result] = server.recovered
        assert result.recording_path == contract.recording_path(folder, "crashed")
        assert result.frames_recovered > 0
        assert verify_recording(result.recording_path).ok
        assert "**1 episodes**" in server.gui.catalog.content
    finally:
        server.close()


def test_server_applies_page_actions_between_ticks(tmp_path: Path) -> None:
    lab = load_conditions(EXAMPLE_CONDITIONS_FILE)
    scene = dataclasses.replace(SCENE, conditions=lab)
    config = TeleopServerConfig(session=SessionConfig(folder=tmp_path), scene=scene, port=0)
    server = TeleopServer(config)
    server.start()
    try:
        gui = server.gui
        assert gui.bowl.options == ("TG", "PS", "PM", "PL", "soup_bowl")
        assert gui.position.options == ("P1", "P2", "P3", "near_left", "far_right")
        assert gui.distractor_set.options == ("paper", "breakfast")
        scene_before = server.session.scene
        gui.bowl.value = "soup_bowl"
        gui.position.value = "near_left"
        gui.distractors.value = True
        gui.distractor_set.value = "breakfast"
        server.request(Action.RESET)
        wait_for(lambda: server.session.scene is not scene_before, "the scene to be rebuilt")
        assert server.session.scene_config.bowl == "soup_bowl"
        assert set(server.session.scene.distractor_xy_m) == {"apple", "jelly_jar"}
        server.request(Action.TOGGLE_RECORDING)
        wait_for(lambda: server.session.frames_written >= 5, "frames to be recorded")
        server.request(Action.SCORE_1)
        server.request(Action.TOGGLE_RECORDING)
        server.request(Action.TOGGLE_RECORDING)  # refused in review: save or discard first
        server.request(Action.SAVE)
        wait_for(lambda: server.session.last_saved is not None, "the episode to be saved")
        with open_recording(server.session.last_saved) as recording:
            recorded = recording.scene_config
            assert recording.metadata.outcome.score_override == 1.0
        assert (recorded["bowl"], recorded["distractor_set"]) == ("soup_bowl", "breakfast")
        [bowl_spec] = recorded["conditions"]["bowls"].values()  # the lab's bowl, in full
        assert (bowl_spec["top_radius_m"], bowl_spec["depth_m"]) == (0.08, 0.05)
        assert recorded["conditions"]["positions_m"] == {"near_left": [-0.20, 0.45]}
        placed_offset_m = np.array(recorded["placed_bowl_xy_m"]) - (-0.20, 0.45)
        assert np.abs(placed_offset_m).max() <= recorded["jitter_m"]
        assert "| soup_bowl | granular | near_left | 1 |" in server.gui.catalog.content
        assert server.session.state is EpisodeState.IDLE
    finally:
        server.close()
