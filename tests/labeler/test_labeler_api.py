"""Every endpoint of the labeler API, through the real app over real recordings and SQLite."""

from __future__ import annotations

import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np
import pytest

from collector.recording.reader import open_recording
from collector.recording.types import BoxPx, box_of_mask
from collector.recording.writer import EpisodeWriter
from labeler.masks import frame_boxes, frame_masks
from labeler.sqlite_store import default_db_path
from tests.labeler_helpers import box, labeler_client, labeler_server, save_body
from tests.recording_helpers import (
    camera,
    gradient_rgb,
    ground_truth,
    write_episode,
    writer_config,
)

FRAMES = 20
EP = "/api/recordings/ep.mcap"


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    write_episode(tmp_path, "ep", range(FRAMES))
    return tmp_path


def test_recordings_list_conditions_progress_and_broken_files(folder: Path) -> None:
    (folder / "junk.mcap").write_bytes(b"not an mcap file" * 20)
    live = folder / "live"
    live.mkdir()
    with EpisodeWriter(writer_config(live, "crashed")) as writer:
        for index in range(30):
            writer.write_frame(index, rgb=gradient_rgb(index), **ground_truth(index))
        (folder / "cut.partial.mcap").write_bytes(writer.partial_path.read_bytes())
    whole = write_episode(live, "copied").read_bytes()
    (folder / "copied.mcap").write_bytes(whole[: len(whole) * 2 // 3])
    with labeler_client(folder) as client:
        client.put(f"{EP}/frames/2", json=save_body([box(1, 1, 20, 20)], 0, verified=True))
        client.post(f"{EP}/preannotate", json={})
        listing = {r["name"]: r for r in client.get("/api/recordings").json()["recordings"]}
        assert sorted(listing) == ["copied.mcap", "cut.partial.mcap", "ep.mcap", "junk.mcap"]
        ep = listing["ep.mcap"]
        assert (ep["bowl"], ep["food"], ep["position"], ep["frame_count"]) == (
            "PS",
            "liquid",
            "P2",
            20,
        )
        assert ep["problem"] is None
        assert ep["progress"] == {"annotated": 16, "verified": 1, "pre_annotated": 15}
        assert "not an MCAP file" in listing["junk.mcap"]["problem"]
        assert not listing["junk.mcap"]["recoverable"]
        assert listing["cut.partial.mcap"]["problem"].startswith("partial")
        assert listing["cut.partial.mcap"]["recoverable"]

        recovered = client.post("/api/recover", json={"name": "cut.partial.mcap"})
        assert recovered.status_code == 200, recovered.text
        assert recovered.json()["name"] == "cut.mcap" and recovered.json()["frames_recovered"] > 0
        listing = {r["name"]: r for r in client.get("/api/recordings").json()["recordings"]}
        assert listing["cut.mcap"]["problem"] is None

        assert listing["copied.mcap"]["problem"] and listing["copied.mcap"]["recoverable"]
        recovered = client.post("/api/recover", json={"name": "copied.mcap"})
        assert recovered.status_code == 200, recovered.text
        assert 0 < recovered.json()["frames_recovered"] < 12
        listing = {r["name"]: r for r in client.get("/api/recordings").json()["recordings"]}
        assert listing["copied.mcap"]["problem"] is None
        assert listing["copied.mcap"]["recovery"].startswith("recovered")
        assert listing["cut.mcap"]["recovery"].startswith("recovered")
        assert listing["ep.mcap"]["recovery"] is None
        assert (folder / "copied.mcap.broken").read_bytes() == whole[: len(whole) * 2 // 3]
        assert client.post("/api/recover", json={"name": "ep.mcap"}).status_code == 422
        assert client.get("/api/recordings/junk.mcap/annotations").status_code == 422


def test_annotations_frames_and_masks(folder: Path) -> None:
    with labeler_client(folder) as client:
        empty = client.get(f"{EP}/annotations").json()
        assert empty == {
            "name": "ep.mcap",
            "frame_count": FRAMES,
            "width_px": 320,
            "height_px": 240,
            "classes": ["bowl"],
            "preannotate_on_open": True,
            "frames": {},
        }
        jpeg = client.get(f"{EP}/frames/7.jpg")
        assert jpeg.headers["content-type"] == "image/jpeg"
        with open_recording(folder / "ep.mcap") as recording:
            assert jpeg.content == recording.frame_jpeg(7)
        assert client.get(f"{EP}/frames/{FRAMES}.jpg").status_code == 404
        assert client.get("/api/recordings/missing.mcap/frames/0.jpg").status_code == 404

        client.put(f"{EP}/frames/7", json=save_body([box(10, 20, 50, 70)], 0))
        saved = client.get(f"{EP}/annotations").json()["frames"]["7"]
        assert saved["boxes"] == [box(10.0, 20.0, 50.0, 70.0)] and saved["keyframe"]
        png = client.get(f"{EP}/frames/7/mask.png")
        assert png.headers["content-type"] == "image/png"
        mask = cv2.imdecode(np.frombuffer(png.content, np.uint8), cv2.IMREAD_GRAYSCALE)
        assert mask.shape == (240, 320) and box_of_mask(mask > 0) == BoxPx(10, 20, 50, 70)
        assert client.get(f"{EP}/frames/{FRAMES}/mask.png").status_code == 404


def test_saves_are_versioned_and_a_stale_save_gets_409(folder: Path) -> None:
    with labeler_client(folder) as client:
        first = client.put(f"{EP}/frames/3", json=save_body([box(1, 2, 30, 40)], 0))
        assert first.status_code == 200 and first.json()["version"] == 1
        tab_b = client.put(f"{EP}/frames/3", json=save_body([box(5, 5, 9, 9)], 1))
        assert tab_b.json()["version"] == 2
        stale = client.put(f"{EP}/frames/3", json=save_body([], 1, verified=True))
        assert stale.status_code == 409
        assert stale.json()["current"]["version"] == 2
        assert stale.json()["current"]["boxes"] == [box(5.0, 5.0, 9.0, 9.0)]
        assert client.get(f"{EP}/annotations").json()["frames"]["3"]["version"] == 2
        assert frame_boxes(folder, folder / "ep.mcap")[3] == [BoxPx(5, 5, 9, 9)]


@pytest.mark.parametrize(
    ("path", "body", "status"),
    [
        ("frames/3", save_body([box(300, 10, 321, 20)], 0), 422),  # outside the image
        ("frames/3", save_body([box(30, 10, 20, 20)], 0), 422),  # empty
        ("frames/3", save_body([box(1, 1, 5, 5, class_name="cup")], 0), 422),  # unknown class
        ("frames/3", save_body([box(1, 1, 5, 5, source="magic")], 0), 422),
        ("frames/3", {**save_body([], 0), "extra": 1}, 422),
        ("frames/3", save_body([box(1, 1, 5, 5)] * 101, 0), 422),
        (f"frames/{FRAMES}", save_body([], 0), 404),
    ],
)
def test_bad_saves_are_refused_and_change_nothing(
    folder: Path, path: str, body: dict, status: int
) -> None:
    with labeler_client(folder) as client:
        assert client.put(f"{EP}/{path}", json=body).status_code == status
        assert client.get(f"{EP}/annotations").json()["frames"] == {}


def test_fill_interpolates_between_keyframes_and_carries_after_the_last(folder: Path) -> None:
    with labeler_client(folder) as client:
        client.put(f"{EP}/frames/2", json=save_body([box(10, 10, 50, 50)], 0))
        client.put(f"{EP}/frames/6", json=save_body([box(30, 20, 70, 60)], 0))
        client.put(f"{EP}/frames/15", json=save_body([], 0, verified=True))  # no bowl here
        assert client.post(f"{EP}/fill", json={}).json() == {"frames_changed": 3 + 8 + 4}
        frames = client.get(f"{EP}/annotations").json()["frames"]
        assert "0" not in frames and "1" not in frames
        assert frames["4"]["boxes"] == [box(20.0, 15.0, 60.0, 55.0, source="interpolated")]
        assert frames["10"]["boxes"] == [box(30.0, 20.0, 70.0, 60.0, source="carried")]
        assert frames["15"]["boxes"] == [] and frames["15"]["verified"]
        assert not frames["4"]["keyframe"]
        client.put(f"{EP}/frames/6", json=save_body([box(50, 20, 90, 60)], 1))
        assert client.post(f"{EP}/fill", json={}).json() == {"frames_changed": 3 + 8 + 4}
        frames = client.get(f"{EP}/annotations").json()["frames"]
        assert frames["4"]["boxes"][0]["x_min"] == 30.0 and frames["4"]["version"] == 2


def test_preannotate_verify_range_and_classes(folder: Path) -> None:
    with labeler_client(folder) as client:
        client.put(f"{EP}/frames/1", json=save_body([box(1, 1, 9, 9)], 0))
        assert client.post(f"{EP}/preannotate", json={}).json() == {"frames_changed": FRAMES - 1}
        frames = client.get(f"{EP}/annotations").json()["frames"]
        assert frames["1"]["boxes"] == [box(1.0, 1.0, 9.0, 9.0)]
        truth = ground_truth(3)["bowl_box"]
        assert frames["3"]["boxes"] == [
            box(truth.x_min, truth.y_min, truth.x_max, truth.y_max, source="pre")
        ]
        assert frames["4"]["boxes"] == []
        assert client.post(f"{EP}/verify", json={"first": 2, "last": 5}).json() == {
            "frames_changed": 4
        }
        assert client.post(f"{EP}/verify", json={"first": 0, "last": 5}).json() == {
            "frames_changed": 2
        }
        frames = client.get(f"{EP}/annotations").json()["frames"]
        assert [frames[str(i)]["verified"] for i in range(8)] == [True] * 6 + [False] * 2
        assert client.post(f"{EP}/verify", json={"first": 5, "last": FRAMES}).status_code == 422

        assert client.get("/api/classes").json() == {"classes": ["bowl"]}
        assert client.put("/api/classes", json={"classes": ["bowl", "cup"]}).status_code == 200
        assert client.get(f"{EP}/annotations").json()["classes"] == ["bowl", "cup"]
        cup = client.put(f"{EP}/frames/9", json=save_body([box(1, 1, 5, 5, class_name="cup")], 1))
        assert cup.status_code == 200
        for bad in ([], ["bowl", "bowl"], ["a\nb"], [" "], ["x" * 65]):
            assert client.put("/api/classes", json={"classes": bad}).status_code == 422
        assert client.get("/api/classes").json() == {"classes": ["bowl", "cup"]}


def test_page_and_its_files_are_served(folder: Path) -> None:
    with labeler_client(folder) as client:
        page = client.get("/")
        assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
        assert '<script type="module" src="/static/labeler.js">' in page.text
        for name in ("labeler.js", "frame_editor.js", "canvas_view.js", "keys.js", "labeler.css"):
            assert client.get(f"/static/{name}").status_code == 200
        assert client.get("/static/__init__.py").status_code == 404
        assert client.get("/static/missing.js").status_code == 404


def test_annotations_live_in_sqlite_beside_the_recordings(folder: Path) -> None:
    before = (folder / "ep.mcap").read_bytes()
    with labeler_client(folder) as client:
        client.put(f"{EP}/frames/0", json=save_body([box(1, 1, 9, 9)], 0))
    assert default_db_path(folder).is_file()
    assert (folder / "ep.mcap").read_bytes() == before


def test_concurrent_frame_fetches_from_a_real_server_get_the_right_frames(folder: Path) -> None:
    write_episode(folder, "other", range(FRAMES))
    with open_recording(folder / "ep.mcap") as ep, open_recording(folder / "other.mcap") as other:
        expected = {
            (name, i): recording.frame_jpeg(i)
            for name, recording in (("ep.mcap", ep), ("other.mcap", other))
            for i in range(FRAMES)
        }
    requests = [key for key in expected for _repeat in range(3)]
    with labeler_server(folder) as (_process, base_url):

        def fetch(key: tuple[str, int]) -> bytes:
            name, index = key
            url = f"{base_url}/api/recordings/{name}/frames/{index}.jpg"
            with urllib.request.urlopen(url, timeout=10) as response:
                return response.read()

        with ThreadPoolExecutor(max_workers=8) as pool:
            fetched = list(pool.map(fetch, requests))
    assert all(jpeg == expected[key] for key, jpeg in zip(requests, fetched, strict=True))


def test_masks_follow_the_recording_resolution_and_deleted_recordings_are_not_exported(
    tmp_path: Path,
) -> None:
    small = write_episode(tmp_path, "small", range(3), camera=camera(64, 48))
    gone = write_episode(tmp_path, "gone", range(3))
    with labeler_client(tmp_path) as client:
        outside = save_body([box(8, 8, 70, 40)], 0)  # wider than the 64 px image
        assert client.put("/api/recordings/small.mcap/frames/1", json=outside).status_code == 422
        assert (
            client.put(
                "/api/recordings/small.mcap/frames/2", json=save_body([box(8, 8, 20, 20)], 0)
            ).status_code
            == 200
        )
        client.put("/api/recordings/gone.mcap/frames/0", json=save_body([box(1, 1, 9, 9)], 0))
        gone.unlink()
        exported = client.post("/api/export", json={"format": "masks"}).json()
    masks = frame_masks(tmp_path, small)
    assert sorted(masks) == [2] and masks[2].shape == (48, 64)
    assert exported["frame_count"] == 1
    assert [p.name for p in Path(exported["folder"]).iterdir()] == ["small_000002.png"]
