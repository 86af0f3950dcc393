"""The public mask API over a real recording and a real SQLite file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from collector.recording.types import BoxPx, box_of_mask
from labeler.annotation import BoxSource, LabeledBox
from labeler.label_store import VersionConflict
from labeler.masks import box_mask, frame_boxes, frame_masks
from labeler.preannotate import preannotate_from_ground_truth, verify_frames
from labeler.recording_paths import RecordingPathError
from labeler.sqlite_store import SqliteLabelStore, default_db_path
from tests.recording_helpers import ground_truth, write_episode


@pytest.fixture
def recording(tmp_path: Path) -> Path:
    return write_episode(tmp_path, "ep", range(10))


def test_box_mask_fills_exactly_the_box_pixels() -> None:
    mask = box_mask([BoxPx(10, 20, 30, 25)], 64, 48)
    assert mask.dtype == np.uint8 and mask.shape == (48, 64)
    assert mask.sum() == 20 * 5
    assert box_of_mask(mask) == BoxPx(10, 20, 30, 25)
    fractional = box_mask([BoxPx(9.6, 19.4, 30.4, 25.5), BoxPx(60, 40, 80, 60)], 64, 48)
    assert box_of_mask(fractional[:, :50]) == BoxPx(10, 19, 30, 25)
    assert fractional[40:, 60:].all() and fractional.max() == 1


def test_preannotation_gives_ground_truth_and_verify_marks_frames(recording: Path) -> None:
    folder = recording.parent
    assert preannotate_from_ground_truth(folder, recording) == 10
    assert preannotate_from_ground_truth(folder, recording) == 0  # never overwrites
    boxes = frame_boxes(folder, recording)
    assert sorted(boxes) == list(range(10))
    assert boxes[3] == [ground_truth(3)["bowl_box"]]
    assert boxes[4] == []  # the bowl was out of view
    assert frame_boxes(folder, recording, verified_only=True) == {}

    assert verify_frames(folder, recording, [1, 3]) == 2
    assert sorted(frame_boxes(folder, recording, verified_only=True)) == [1, 3]
    assert verify_frames(folder, recording) == 8
    masks = frame_masks(folder, recording, verified_only=True)
    assert masks[3].shape == (240, 320)
    assert box_of_mask(masks[3]) == BoxPx(13, 20, 113, 141)
    assert masks[4].sum() == 0
    assert frame_boxes(folder, recording, class_name="cup") == {i: [] for i in range(10)}
    with pytest.raises(IndexError):
        verify_frames(folder, recording, [10])


def test_store_versions_conflict_and_classes(recording: Path) -> None:
    with SqliteLabelStore(default_db_path(recording.parent)) as store:
        box = LabeledBox(BoxPx(1, 2, 30, 40), "bowl", BoxSource.HAND)
        first = store.save("ep.mcap", 2, [box], verified=False, base_version=0)
        assert first.version == 1 and first.is_keyframe
        with pytest.raises(VersionConflict) as conflict:
            store.save("ep.mcap", 2, [], verified=True, base_version=0)
        assert conflict.value.current.boxes == (box,)
        assert store.get("ep.mcap", 2).boxes == (box,)
        assert store.save("ep.mcap", 2, [], verified=True, base_version=1).version == 2
        assert store.classes() == ["bowl"]
        store.set_classes(["bowl", "cup"])
        assert store.classes() == ["bowl", "cup"]
        progress = store.progress("ep.mcap")
        assert (progress.annotated, progress.verified) == (0, 1)
    db_mode = SqliteLabelStore(default_db_path(recording.parent))
    assert db_mode._db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    db_mode.close()


def test_recordings_outside_the_folder_are_refused(recording: Path, tmp_path: Path) -> None:
    other = write_episode(tmp_path / "..", f"outside_{tmp_path.name}", range(2))
    try:
        with pytest.raises(RecordingPathError):
            frame_boxes(recording.parent, other)
    finally:
        other.unlink()
