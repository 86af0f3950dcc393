"""Keyframe interpolation and carry-forward over a real SQLite store."""

from __future__ import annotations

from pathlib import Path

import pytest

from collector.recording.types import BoxPx
from labeler.annotation import BoxSource, LabeledBox
from labeler.fill import fill_recording
from labeler.sqlite_store import SqliteLabelStore

FRAMES = 10


def hand(x_min: float, class_name: str = "bowl") -> LabeledBox:
    return LabeledBox(BoxPx(x_min, 10, x_min + 40, 50), class_name, BoxSource.HAND)


@pytest.fixture
def store(tmp_path: Path) -> SqliteLabelStore:
    with SqliteLabelStore(tmp_path / "labels.sqlite") as opened:
        yield opened


def boxes(store: SqliteLabelStore) -> dict[int, list[tuple[float, str, str]]]:
    return {
        index: [(b.box.x_min, b.class_name, b.source.value) for b in annotation.boxes]
        for index, annotation in store.frames("ep.mcap").items()
    }


def test_matching_keyframes_interpolate_each_box(store: SqliteLabelStore) -> None:
    store.save("ep.mcap", 0, [hand(0), hand(100, "cup")], verified=False, base_version=0)
    store.save("ep.mcap", 4, [hand(40), hand(60, "cup")], verified=False, base_version=0)
    assert fill_recording(store, "ep.mcap", FRAMES) == 3 + 5
    filled = boxes(store)
    assert filled[1] == [(10.0, "bowl", "interpolated"), (90.0, "cup", "interpolated")]
    assert filled[9] == [(40.0, "bowl", "carried"), (60.0, "cup", "carried")]
    assert fill_recording(store, "ep.mcap", FRAMES) == 0  # nothing left to change


def test_keyframes_with_other_classes_carry_instead(store: SqliteLabelStore) -> None:
    store.save("ep.mcap", 0, [hand(0)], verified=False, base_version=0)
    store.save("ep.mcap", 3, [hand(30), hand(90, "cup")], verified=False, base_version=0)
    fill_recording(store, "ep.mcap", FRAMES)
    filled = boxes(store)
    assert filled[2] == [(0.0, "bowl", "carried")]
    assert filled[5] == [(30.0, "bowl", "carried"), (90.0, "cup", "carried")]


def test_fill_leaves_verified_pre_annotated_and_emptied_frames(store: SqliteLabelStore) -> None:
    pre = LabeledBox(BoxPx(5, 5, 25, 25), "bowl", BoxSource.PRE)
    store.save("ep.mcap", 0, [hand(0)], verified=False, base_version=0)
    store.save("ep.mcap", 2, [pre], verified=False, base_version=0)
    store.save("ep.mcap", 3, [], verified=False, base_version=0)  # the user removed the box
    store.save("ep.mcap", 4, [hand(70)], verified=True, base_version=0)
    carried = LabeledBox(BoxPx(1, 1, 9, 9), "bowl", BoxSource.CARRIED)
    store.save("ep.mcap", 5, [carried], verified=True, base_version=0)
    store.save("ep.mcap", 8, [hand(80)], verified=False, base_version=0)
    fill_recording(store, "ep.mcap", FRAMES)
    filled = boxes(store)
    assert filled[1] == [(17.5, "bowl", "interpolated")]
    assert filled[2] == [(5.0, "bowl", "pre")]
    assert filled[3] == []
    assert filled[5] == [(1.0, "bowl", "carried")]
    assert filled[6] == [(75.0, "bowl", "interpolated")]
    assert filled[9] == [(80.0, "bowl", "carried")]
    assert store.get("ep.mcap", 4).verified
