"""`verify_recording` passes files that follow the contract and names what breaks it."""

from __future__ import annotations

from collector.recording import contract
from collector.recording.verify import verify_recording
from tests.recording_helpers import write_episode, write_raw_mcap


def test_a_written_episode_verifies(tmp_path):
    report = verify_recording(write_episode(tmp_path, frame_indices=range(40)))
    assert report.ok and report.problems == () and report.frame_count == 40


def test_a_file_built_by_hand_to_the_contract_verifies(tmp_path):
    assert verify_recording(write_raw_mcap(tmp_path / "raw.mcap", 6)).problems == ()


def test_a_skipped_frame_breaks_the_cadence(tmp_path):
    report = verify_recording(write_episode(tmp_path, frame_indices=[0, 1, 2, 4, 5]))
    assert not report.ok
    assert report.problems[0].startswith(
        "broken cadence: frame 3 is at 133.333 ms, expected 100.000"
    )


def test_a_frame_off_the_grid_breaks_the_cadence(tmp_path):
    path = write_raw_mcap(tmp_path / "jitter.mcap", 6, time_offsets_ns={4: 1_000})
    [problem] = verify_recording(path).problems
    assert problem.startswith("broken cadence: frame 4 is at 133.334 ms, expected 133.333 ms")


def test_unpaired_topics_fail_verification(tmp_path):
    skip = frozenset({(contract.TOPIC_FOOD_STATE, 0), (contract.TOPIC_FOOD_STATE, 3)})
    path = write_raw_mcap(tmp_path / "unpaired.mcap", 6, skip=skip)
    [problem] = verify_recording(path).problems
    assert problem.startswith(f"unpaired topics: {contract.TOPIC_FOOD_STATE} has 4 messages for 6")


def test_a_calibration_that_disagrees_with_the_metadata_fails(tmp_path):
    overrides = {contract.METADATA_CAMERA: {contract.KEY_FX_PX: "500.0"}}
    path = write_raw_mcap(tmp_path / "calibration.mcap", 3, metadata_overrides=overrides)
    problems = verify_recording(path).problems
    assert problems and all("calibration differs from the camera metadata" in p for p in problems)
