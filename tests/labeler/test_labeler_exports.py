"""Exports read back by independent readers, and the all-or-nothing Pascal VOC import."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import cv2
import pytest
from fastapi.testclient import TestClient
from pycocotools.coco import COCO

from labeler.sqlite_store import default_db_path
from labeler.voc_import import read_voc_folder
from tests.labeler_helpers import box, labeler_client, save_body
from tests.recording_helpers import write_episode

EP = "/api/recordings/ep.mcap"


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    recordings = tmp_path / "recordings"
    recordings.mkdir()
    write_episode(recordings, "ep", range(8))
    return recordings


def label(client: TestClient) -> None:
    assert client.put("/api/classes", json={"classes": ["bowl", "cup"]}).status_code == 200
    saves = {
        0: save_body([box(0, 0, 100, 80)], 0, verified=True),
        1: save_body([box(10, 20, 110, 140, source="pre")], 0),
        2: save_body([box(5, 6, 50, 60), box(200, 100, 320, 240, class_name="cup")], 0, True),
        3: save_body([], 0, verified=True),
    }
    for index, body in saves.items():
        assert client.put(f"{EP}/frames/{index}", json=body).status_code == 200


def export(client: TestClient, export_format: str, verified_only: bool = False) -> Path:
    response = client.post(
        "/api/export", json={"format": export_format, "verified_only": verified_only}
    )
    assert response.status_code == 200, response.text
    return Path(response.json()["folder"])


def test_coco_export_reads_back_in_pycocotools(folder: Path) -> None:
    with labeler_client(folder) as client:
        label(client)
        out = export(client, "coco")
        verified_out = export(client, "coco", verified_only=True)
    coco = COCO(str(out / "annotations.json"))
    assert [c["name"] for c in coco.loadCats(coco.getCatIds())] == ["bowl", "cup"]
    images = {image["file_name"]: image for image in coco.loadImgs(coco.getImgIds())}
    assert sorted(images) == [f"ep_00000{i}.jpg" for i in range(4)]
    frame_2 = coco.loadAnns(coco.getAnnIds(imgIds=images["ep_000002.jpg"]["id"]))
    assert [a["bbox"] for a in frame_2] == [[5, 6, 45, 54], [200, 100, 120, 140]]
    assert [coco.loadCats(a["category_id"])[0]["name"] for a in frame_2] == ["bowl", "cup"]
    assert coco.getAnnIds(imgIds=images["ep_000003.jpg"]["id"]) == []
    mask = coco.annToMask(frame_2[0])
    assert mask.shape == (240, 320) and mask[6:60, 5:50].all()
    for name in images:
        assert cv2.imread(str(out / "images" / name)).shape == (240, 320, 3)
    verified = json.loads((verified_out / "annotations.json").read_text())
    assert [image["file_name"] for image in verified["images"]] == [
        "ep_000000.jpg",
        "ep_000002.jpg",
        "ep_000003.jpg",
    ]


def test_voc_export_has_labelimg_fields(folder: Path) -> None:
    with labeler_client(folder) as client:
        label(client)
        out = export(client, "voc")
    assert sorted(p.name for p in out.glob("*.xml")) == [f"ep_00000{i}.xml" for i in range(4)]
    root = ElementTree.parse(out / "ep_000002.xml").getroot()
    assert root.tag == "annotation" and root.get("verified") == "yes"
    assert root.findtext("folder") == out.name
    assert root.findtext("filename") == "ep_000002.jpg"
    assert Path(root.findtext("path")) == (out / "ep_000002.jpg").resolve()
    assert root.findtext("source/database") == "Unknown"
    assert [root.findtext(f"size/{tag}") for tag in ("width", "height", "depth")] == [
        "320",
        "240",
        "3",
    ]
    assert root.findtext("segmented") == "0"
    objects = root.findall("object")
    assert [o.findtext("name") for o in objects] == ["bowl", "cup"]
    for voc_object in objects:
        assert voc_object.findtext("pose") == "Unspecified"
        assert voc_object.findtext("truncated") == "0" and voc_object.findtext("difficult") == "0"
    bndbox = [int(objects[1].findtext(f"bndbox/{tag}")) for tag in ("xmin", "ymin", "xmax", "ymax")]
    assert bndbox == [201, 101, 320, 240]  # 1-based, inclusive
    assert ElementTree.parse(out / "ep_000001.xml").getroot().get("verified") is None
    assert (out / "ep_000002.jpg").read_bytes()[:2] == b"\xff\xd8"


def test_yolo_and_mask_exports(folder: Path) -> None:
    with labeler_client(folder) as client:
        label(client)
        yolo = export(client, "yolo")
        masks = export(client, "masks")
    assert (yolo / "classes.txt").read_text() == "bowl\ncup\n"
    rows = [line.split() for line in (yolo / "ep_000002.txt").read_text().splitlines()]
    assert rows[1] == ["1", "0.812500", "0.708333", "0.375000", "0.583333"]
    assert (yolo / "ep_000003.txt").read_text() == ""
    assert (yolo / "ep_000003.jpg").is_file()
    mask = cv2.imread(str(masks / "ep_000000.png"), cv2.IMREAD_GRAYSCALE)
    assert mask.shape == (240, 320) and mask[:80, :100].min() == 255 and mask.sum() == 255 * 8000


def test_voc_import_round_trips_an_export(folder: Path, tmp_path: Path) -> None:
    with labeler_client(folder) as client:
        label(client)
        before = client.get(f"{EP}/annotations").json()["frames"]
        out = export(client, "voc")
    default_db_path(folder).unlink()
    with labeler_client(folder) as client:
        client.put("/api/classes", json={"classes": ["bowl", "cup"]})
        documents = [{"name": d.name, "xml": d.xml.decode()} for d in read_voc_folder(out)]
        response = client.post("/api/import/voc", json={"documents": documents})
        assert response.json() == {"imported_frames": 4, "problems": []}
        after = client.get(f"{EP}/annotations").json()["frames"]
    assert sorted(after) == sorted(before)
    for index, frame in after.items():
        assert frame["verified"] == before[index]["verified"]
        assert [b["source"] for b in frame["boxes"]] == ["imported"] * len(frame["boxes"])
        strip = [{k: v for k, v in b.items() if k != "source"} for b in frame["boxes"]]
        assert strip == [
            {k: v for k, v in b.items() if k != "source"} for b in before[index]["boxes"]
        ]


VOC_TEMPLATE = """<annotation>
  <filename>{filename}</filename>
  <size><width>{width}</width><height>240</height><depth>3</depth></size>
  <object><name>{name}</name><bndbox>
    <xmin>{xmin}</xmin><ymin>1</ymin><xmax>{xmax}</xmax><ymax>50</ymax>
  </bndbox></object>
</annotation>"""


def voc(
    filename: str = "ep_000001.jpg",
    name: str = "bowl",
    xmin: int = 1,
    xmax: int = 60,
    width: int = 320,
) -> str:
    return VOC_TEMPLATE.format(filename=filename, name=name, xmin=xmin, xmax=xmax, width=width)


def test_a_voc_import_with_problems_reports_each_and_imports_nothing(folder: Path) -> None:
    bomb = (
        '<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
        '<!ENTITY lol2 "&lol;&lol;&lol;&lol;">]><annotation>&lol2;</annotation>'
    )
    documents = {
        "good.xml": voc(),
        "class.xml": voc("ep_000002.jpg", name="plate"),
        "outside.xml": voc("ep_000003.jpg", xmax=400),
        "frame.xml": voc("ep_000099.jpg"),
        "recording.xml": voc("other_000001.jpg"),
        "name.xml": voc("holiday.jpg"),
        "size.xml": voc("ep_000004.jpg", width=640),
        "twice.xml": voc(),
        "broken.xml": "<annotation><filename>",
        "bomb.xml": bomb,
    }
    with labeler_client(folder) as client:
        body = {"documents": [{"name": n, "xml": x} for n, x in documents.items()]}
        response = client.post("/api/import/voc", json=body)
        assert response.status_code == 422
        problems = response.json()["problems"]
        assert response.json()["imported_frames"] == 0
        assert client.get(f"{EP}/annotations").json()["frames"] == {}
        assert client.post(
            "/api/import/voc", json={"documents": [body["documents"][0]]}
        ).json() == {
            "imported_frames": 1,
            "problems": [],
        }
    by_file = {name: [p for p in problems if p.startswith(f"{name}:")] for name in documents}
    assert by_file["good.xml"] == []
    assert "unknown class 'plate'" in by_file["class.xml"][0]
    assert "outside the 320x240 image" in by_file["outside.xml"][0]
    assert "has no frame 99" in by_file["frame.xml"][0]
    assert "matches no readable recording" in by_file["recording.xml"][0]
    assert "is not named <recording>_<frame>.jpg" in by_file["name.xml"][0]
    assert "640x240 is not the recording's 320x240" in by_file["size.xml"][0]
    assert "given twice" in by_file["twice.xml"][0]
    assert "not well-formed XML" in by_file["broken.xml"][0]
    assert "entity declarations" in by_file["bomb.xml"][0]
