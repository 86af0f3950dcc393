"""The teleop session and CLI without a browser: episodes through their states, real files."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
import pytest

from collector.capture.episode_recorder import RecorderConfig
from collector.recording import contract
from collector.recording.arm_motion import ARM_STILL_TOLERANCE_RAD
from collector.recording.catalog import list_recordings
from collector.recording.metadata import FrameRange, RecoveryInfo
from collector.recording.reader import open_recording
from collector.recording.verify import verify_recording
from collector.recording.writer import EpisodeWriter
from collector.sim.condition_file import load_conditions
from collector.sim.scene_config import SceneConfig
from collector.teleop.cli import main, parse_config
from collector.teleop.data_warnings import WarningKind
from collector.teleop.gui import (
    Action,
    catalog_html,
    review_markdown,
    status_markdown,
    wrapping_html,
)
from collector.teleop.realtime_pacer import RealTimePacer
from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import EpisodeState, SessionConfig, TeleopSession
from collector.teleop.view import FULL_DETAIL, ViewDetail
from tests.conditions_helpers import EXAMPLE_CONDITIONS_FILE
from tests.recording_helpers import gradient_rgb, ground_truth, write_episode, writer_config
from tests.teleop_browser_helpers import wait_for

SCENE = SceneConfig(food_pieces=10)
WRIST_IN_FRONT_OF_THE_BOWL_RAD = (-1.75, -0.8, 1.2, -1.5, -1.5708, 0.0)  # seen from the camera


@pytest.fixture
def session(tmp_path: Path) -> TeleopSession:
    return TeleopSession(SessionConfig(folder=tmp_path, operator="tester"), SCENE)


def record_ticks(session: TeleopSession, ticks: int) -> None:
    pos_m, rot = session.controller.goal_pose
    session.controller.set_goal_pose(pos_m + np.array([0.0, 0.0, -0.05]), rot)
    for _ in range(ticks):
        session.tick()


def idle_ticks(session: TeleopSession, ticks: int) -> None:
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
    review = session.review
    assert review is not None and review.frame_count == 31  # one every two 60 Hz ticks for 1 s
    record_ticks(session, 30)  # the arm may move on in review; nothing more is recorded
    review.keep(0, 30)
    path = session.save(score_override=0.7)
    assert session.state is EpisodeState.IDLE and not partial.exists()
    assert verify_recording(path).ok
    with open_recording(path) as recording:
        assert len(recording) == 31
        assert recording.metadata.outcome.score == score
        assert recording.metadata.outcome.score_override == 0.7
        tip_drop_m = recording.tip_pose(0).position_m[2] - recording.tip_pose(30).position_m[2]
        assert tip_drop_m > 0.03


def test_the_episode_starts_when_the_spoon_first_moves(session: TeleopSession) -> None:
    partial = session.start()
    idle_ticks(session, 90)  # 1.5 s of the operator reaching for the mouse
    assert partial.exists() and session.frames_written == 0 and session.waiting_for_motion
    start_rad = session.station.joint_positions_rad
    record_ticks(session, 30)
    assert not session.waiting_for_motion
    session.stop()
    with open_recording(session.review.path) as recording:
        joints = np.array([recording.joints(index) for index in range(len(recording))])
    lead_in_frames = round(contract.STILL_START_S * contract.DEFAULT_CAMERA_HZ)
    still = np.abs(joints - start_rad).max(axis=1) <= ARM_STILL_TOLERANCE_RAD
    assert still[:lead_in_frames].all() and not still[lead_in_frames]
    assert verify_recording(session.review.path).ok
    session.discard()
    assert list(session.config.folder.iterdir()) == []


def test_review_trims_the_idle_tail_and_keeps_exact_30_hz(session: TeleopSession) -> None:
    session.start()
    record_ticks(session, 40)  # the 5 cm move and the servos settling
    idle_ticks(session, 180)  # 3 s of the arm held after the demonstration
    session.stop()
    review = session.review
    assert review is not None and review.frame_count == 111
    tail_frames = round(session.config.tail_kept_s * contract.DEFAULT_CAMERA_HZ)
    assert review.kept == review.default and review.default.first == 0
    assert review.default.last < review.frame_count - 60  # most of the 3 s hold removed
    with open_recording(review.path) as recording:
        joints = np.array([recording.joints(index) for index in range(len(recording))])
        kept_jpegs = [recording.frame_jpeg(index) for index in range(review.default.last + 1)]
    settled_from = review.default.last - tail_frames
    assert np.abs(joints[settled_from:] - joints[-1]).max() <= ARM_STILL_TOLERANCE_RAD
    assert np.abs(joints[settled_from - 1] - joints[-1]).max() > ARM_STILL_TOLERANCE_RAD
    path = session.save()
    assert verify_recording(path).ok
    with open_recording(path) as saved:
        assert len(saved) == review.default.count
        times_ns = np.array([saved.timestamp_ns(index) for index in range(len(saved))])
        expected_ns = [round(index * 1e9 / 30) for index in range(len(saved))]
        np.testing.assert_array_equal(times_ns - times_ns[0], expected_ns)
        assert [saved.frame_jpeg(index) for index in range(len(saved))] == kept_jpegs
        assert saved.metadata.outcome.score == session.last_auto_score


def test_review_refuses_too_few_frames_in_one_line(session: TeleopSession) -> None:
    session.start()
    record_ticks(session, 40)
    session.stop()
    review = session.review
    with pytest.raises(ValueError) as refused:
        review.keep(10, 10 + contract.MIN_EPISODE_FRAMES - 2)
    message = str(refused.value)
    assert "\n" not in message and review.path.name in message
    assert f"a recording keeps at least {contract.MIN_EPISODE_FRAMES}" in message
    assert review.kept == review.default and session.state is EpisodeState.REVIEW
    review.keep(2, 1 + contract.MIN_EPISODE_FRAMES)
    with open_recording(session.save()) as saved:
        assert len(saved) == contract.MIN_EPISODE_FRAMES and saved.frame_number(0) == 2


def test_hiding_the_bowl_while_recording_warns_then_and_in_review(
    session: TeleopSession,
) -> None:
    session.start()
    record_ticks(session, 4)
    session.controller.set_joint_goal(np.array(WRIST_IN_FRONT_OF_THE_BOWL_RAD))
    idle_ticks(session, 90)
    assert WarningKind.BOWL_HIDDEN in [warning.kind for warning in session.active_warnings]
    status = status_markdown(
        session.state.value,
        session.recording_s,
        session.frames_written,
        1.0,
        None,
        "",
        warnings=tuple(session.active_warnings),
    )
    assert f"⚠️ **{WarningKind.BOWL_HIDDEN.value}**: " in status
    session.stop()
    assert session.active_warnings == []
    [hidden] = [w for w in session.review.warnings if w.warning.kind is WarningKind.BOWL_HIDDEN]
    assert 0 < hidden.first_frame < hidden.last_frame == session.review.frame_count - 1
    review_text = review_markdown(session.review, session.config.warnings, None)
    assert f"bowl hidden from the camera, frames {hidden.first_frame}-" in review_text
    session.discard()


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
    record_ticks(session, 20)
    session.stop()
    session.save(score_override=1.0)
    [listing] = list_recordings(session.config.folder)
    catalog = catalog_html([listing])
    assert "<b>1 episode</b>" in catalog
    assert "<td>TG / granular / P1</td>" in catalog and f"<td>{listing.duration_s:.1f} s</td>"
    assert f"<td>1 (automatic {listing.outcome.score:g})</td>" in catalog
    hostile = dataclasses.replace(listing, path=listing.path.with_name("<img src=x>_*a*.mcap"))
    shown = catalog_html([hostile, listing])
    assert "<b>2 episodes</b>" in shown and "<img" not in shown and "&#95;&#42;a&#42;" in shown
    assert 'style="overflow-wrap:anywhere"' in shown  # long names wrap, never clipped
    lost = RecoveryInfo("ep.partial.mcap", "2026-12-16T00:00:00Z", (FrameRange(140, 146),))
    recovered = catalog_html([dataclasses.replace(listing, recovery=lost)])
    assert "recovered, 7 frames lost (140-146)</li>" in recovered
    assert "Falling behind" in status_markdown("recording", 1.0, 30, 0.5, None, "")
    assert "Falling behind" not in status_markdown("recording", 1.0, 30, 1.0, None, "")
    overridden = status_markdown("review", 1.0, 30, 1.0, 1.0, "", score_override=0.7)
    assert "**Score:** override 0.7 (automatic 1)" in overridden
    waiting = status_markdown("recording", 0.0, 0, 1.0, None, "", waiting_for_motion=True)
    assert "**Episode:** recording (waiting for the spoon to move)" in waiting
    slow = status_markdown("recording", 1.0, 30, 0.24, None, "", sim_speed=0.25)
    assert "**Real-time factor:** 0.24 (slow motion: 0.25×)" in slow
    assert "Falling behind" not in slow
    assert "Falling behind" in status_markdown("recording", 1, 30, 0.2, None, "", sim_speed=0.25)


def test_a_slow_motion_pacer_spaces_its_ticks_by_the_speed() -> None:
    pacer = RealTimePacer(0.01, speed=0.25)
    assert pacer.period_s == pytest.approx(0.04) and pacer.real_time_factor == 0.25
    started_s = time.perf_counter()
    for _ in range(10):
        pacer.wait()
    assert time.perf_counter() - started_s >= 10 * 0.04 * 0.9  # ticks are never early
    assert pacer.real_time_factor <= 0.25 * 1.05
    with pytest.raises(ValueError, match="above 0"):
        RealTimePacer(0.01, speed=0.0)


def test_cli_refuses_a_simulation_speed_out_of_range(capsys: pytest.CaptureFixture) -> None:
    for speed in ("0", "1.5"):
        assert main(["--sim-speed", speed]) == 2
        error = capsys.readouterr().err
        assert error == f"avil-collect: error: --sim-speed must be in (0, 1]; got {speed}\n"


def test_cli_sets_the_lead_in_and_the_kept_tail(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    default = parse_config([str(tmp_path)]).session
    assert default.lead_in_s == default.tail_kept_s == contract.STILL_START_S
    session = parse_config([str(tmp_path), "--lead-in-s", "0.25", "--tail-kept-s", "1.5"]).session
    assert (session.lead_in_s, session.tail_kept_s) == (0.25, 1.5)
    for option in ("--lead-in-s", "--tail-kept-s"):
        for seconds in ("-1", "nan"):
            assert main([str(tmp_path), option, seconds]) == 2
            error = capsys.readouterr().err
            assert (
                error
                == f"avil-collect: error: {option} {seconds}: must be a number of seconds >= 0\n"
            )


@pytest.mark.parametrize("seconds", [-0.5, float("nan")])
@pytest.mark.parametrize("field", ["lead_in_s", "tail_kept_s"])
def test_session_config_refuses_a_negative_or_nan_time(
    tmp_path: Path, field: str, seconds: float
) -> None:
    with pytest.raises(ValueError, match=f"^{field} {seconds:g}: must be a number of seconds"):
        SessionConfig(folder=tmp_path, **{field: seconds})
    with pytest.raises(ValueError, match=r"^lead_in_s .*: must be a number of seconds"):
        RecorderConfig(tmp_path, "episode", "operator", lead_in_s=seconds)


def test_cli_full_detail_draws_the_meshes_as_loaded(tmp_path: Path) -> None:
    light = parse_config([str(tmp_path)])
    full = parse_config([str(tmp_path), "--full-detail"])
    assert light.view_detail == ViewDetail() and light.view_detail.max_faces_per_mesh
    assert full.view_detail == FULL_DETAIL and full.view_detail.max_faces_per_mesh is None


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
        assert "<b>1 episode</b>" in server.gui.catalog.content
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
        # The arm stays still: the frames wait for it to move, and stopping keeps the last
        # STILL_START_S of them.
        wait_for(lambda: server.session.station.time_s > 1.0, "a second of recording")
        assert server.session.waiting_for_motion
        server.request(Action.SCORE_1)
        wait_for(lambda: "override 1" in server.gui.status.content, "the override in the status")
        server.request(Action.TOGGLE_RECORDING)
        server.request(Action.TOGGLE_RECORDING)  # refused in review: save or discard first
        server.request(Action.SAVE)
        wait_for(lambda: server.session.last_saved is not None, "the episode to be saved")
        with open_recording(server.session.last_saved) as recording:
            recorded = recording.scene_config
            assert recording.metadata.outcome.score_override == 1.0
            assert len(recording) == round(contract.STILL_START_S * contract.DEFAULT_CAMERA_HZ) + 1
        assert (recorded["bowl"], recorded["distractor_set"]) == ("soup_bowl", "breakfast")
        [bowl_spec] = recorded["conditions"]["bowls"].values()  # the lab's bowl, in full
        assert (bowl_spec["top_radius_m"], bowl_spec["depth_m"]) == (0.08, 0.05)
        assert recorded["conditions"]["positions_m"] == {"near_left": [-0.20, 0.45]}
        placed_offset_m = np.array(recorded["placed_bowl_xy_m"]) - (-0.20, 0.45)
        assert np.abs(placed_offset_m).max() <= recorded["jitter_m"]
        assert "<td>soup_bowl / granular / near_left</td>" in server.gui.catalog.content
        assert server.session.state is EpisodeState.IDLE
    finally:
        server.close()


def test_the_page_deletes_only_an_episode_of_its_list(tmp_path: Path) -> None:
    folder, outside = tmp_path / "recordings", tmp_path / "elsewhere"
    for name in ("kept", "other"):
        write_episode(folder, name, range(8))
    stranger = write_episode(outside, "outside", range(8))
    config = TeleopServerConfig(session=SessionConfig(folder=folder), scene=SCENE, port=0)
    server = TeleopServer(config)
    server.start()
    try:
        assert server.gui.delete_choice.options == ("kept.mcap", "other.mcap")
        partial = contract.partial_path(folder, "live")
        partial.write_bytes(b"")
        for name in ("../elsewhere/outside.mcap", str(stranger), partial.name, "none.mcap"):
            server.request_delete(name)
            refusal = wrapping_html(f"{name}: not a recording of {folder} that can be deleted")
            wait_for(lambda refusal=refusal: refusal in server.gui.status.content, refusal)
        assert stranger.exists() and partial.exists()
        server.request_delete("other.mcap")
        wait_for(lambda: not (folder / "other.mcap").exists(), "other.mcap to be deleted")
        wait_for(lambda: "<b>1 episode</b>" in server.gui.catalog.content, "the list")
        assert server.gui.delete_choice.options == ("kept.mcap",)
        assert (folder / "kept.mcap").exists()
    finally:
        server.close()
