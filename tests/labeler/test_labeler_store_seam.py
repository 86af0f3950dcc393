"""The app works on any `LabelStore`: the same API calls, with the same answers, over the
SQLite store and over a dict-backed store written here."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path

import cv2
import numpy as np
import pytest

from collector.recording.types import BoxPx, box_of_mask
from labeler.annotation import DEFAULT_CLASS, FrameAnnotation
from labeler.label_store import FrameUpdate, LabelStore
from labeler.sqlite_store import SqliteLabelStore, default_db_path
from labeler.voc_import import read_voc_folder
from tests.labeler_helpers import box, labeler_client, save_body
from tests.recording_helpers import ground_truth, write_episode

FRAMES = 12
EP = "/api/recordings/ep.mcap"


class DictLabelStore(LabelStore):
    """Frames in a dict and the class list in a list, gone with the process."""

    def __init__(self) -> None:
        self._frames: dict[tuple[str, int], FrameAnnotation] = {}
        self._classes: list[str] = []

    def get(self, recording: str, frame_index: int) -> FrameAnnotation:
        never_saved = FrameAnnotation(recording, frame_index, (), False, 0, None)
        return self._frames.get((recording, frame_index), never_saved)

    def frames(self, recording: str) -> dict[int, FrameAnnotation]:
        return {i: a for (r, i), a in sorted(self._frames.items()) if r == recording}

    def recordings(self) -> list[str]:
        return sorted({recording for recording, _ in self._frames})

    def update_frames(
        self, recording: str, frame_indices: Iterable[int], update: FrameUpdate
    ) -> list[FrameAnnotation]:
        now_utc = datetime.now(UTC).isoformat(timespec="milliseconds")
        changed = []
        for frame_index in frame_indices:
            current = self.get(recording, frame_index)
            new = update(current)
            if new is not None:
                changed.append(replace(new, version=current.version + 1, updated_utc=now_utc))
        # stored only once every update has run, so an exception leaves the frames as they were
        self._frames.update({(recording, a.frame_index): a for a in changed})
        return changed

    def classes(self) -> list[str]:
        return list(self._classes) or [DEFAULT_CLASS]

    def set_classes(self, names: Sequence[str]) -> None:
        if not names or len(set(names)) != len(names):
            raise ValueError("the class list must be non-empty and without repeats")
        self._classes = list(names)


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    recordings = tmp_path / "recordings"
    recordings.mkdir()
    write_episode(recordings, "ep", range(FRAMES))
    return recordings


@pytest.fixture(params=["sqlite", "dict"])
def store(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[LabelStore]:
    if request.param == "dict":
        yield DictLabelStore()
        return
    with SqliteLabelStore(tmp_path / "elsewhere.sqlite") as sqlite:
        yield sqlite


def test_labeling_a_recording_answers_the_same_over_any_label_store(
    folder: Path, store: LabelStore
) -> None:
    with labeler_client(folder, store) as client:
        assert client.put("/api/classes", json={"classes": ["bowl", "cup"]}).status_code == 200
        saved = client.put(f"{EP}/frames/2", json=save_body([box(10, 10, 50, 50)], 0))
        assert saved.status_code == 200 and saved.json()["version"] == 1
        stale = client.put(f"{EP}/frames/2", json=save_body([], 0))
        assert stale.status_code == 409 and stale.json()["current"]["version"] == 1
        client.put(f"{EP}/frames/6", json=save_body([box(30, 20, 70, 60)], 0))

        assert client.post(f"{EP}/fill", json={}).json() == {"frames_changed": 3 + 5}
        assert client.post(f"{EP}/preannotate", json={}).json() == {"frames_changed": 2}
        verify = client.post(f"{EP}/verify", json={"first": 0, "last": 3})
        assert verify.json() == {"frames_changed": 4}

        opened = client.get(f"{EP}/annotations").json()
        assert opened["classes"] == ["bowl", "cup"]
        frames = opened["frames"]
        assert sorted(frames, key=int) == [str(i) for i in range(FRAMES)]
        truth = ground_truth(0)["bowl_box"]
        assert frames["0"]["boxes"] == [
            box(truth.x_min, truth.y_min, truth.x_max, truth.y_max, source="pre")
        ]
        assert frames["4"]["boxes"] == [box(20.0, 15.0, 60.0, 55.0, source="interpolated")]
        assert frames["9"]["boxes"] == [box(30.0, 20.0, 70.0, 60.0, source="carried")]
        assert [frames[str(i)]["verified"] for i in range(5)] == [True] * 4 + [False]
        assert frames["2"]["version"] == 2 and frames["2"]["keyframe"]

        png = client.get(f"{EP}/frames/2/mask.png").content
        mask = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_GRAYSCALE)
        assert box_of_mask(mask > 0) == BoxPx(10, 10, 50, 50)

        (listed,) = client.get("/api/recordings").json()["recordings"]
        assert listed["progress"] == {"annotated": FRAMES, "verified": 4, "pre_annotated": 2}

        exported = client.post("/api/export", json={"format": "voc", "verified_only": True})
        assert exported.json()["frame_count"] == 4 and exported.json()["box_count"] == 4
        exported_files = read_voc_folder(Path(exported.json()["folder"]))
        documents = [{"name": d.name, "xml": d.xml.decode()} for d in exported_files]
        imported = client.post("/api/import/voc", json={"documents": documents})
        assert imported.json() == {"imported_frames": 4, "problems": []}
        frames = client.get(f"{EP}/annotations").json()["frames"]
        assert [frames[str(i)]["boxes"][0]["source"] for i in range(5)] == ["imported"] * 4 + [
            "interpolated"
        ]

    # the app kept its labels in the store it was given, and left that store open
    assert not default_db_path(folder).exists()
    assert store.recordings() == ["ep.mcap"]
    assert store.get("ep.mcap", 2).boxes[0].box == BoxPx(10, 10, 50, 50)
    assert store.classes() == ["bowl", "cup"]
