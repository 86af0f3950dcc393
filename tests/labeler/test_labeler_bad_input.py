"""Odd input to the labeler: each is a one-line 4xx (or an unreadable entry in the list),
never a 500, and changes nothing on disk."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from labeler.annotation import MAX_BOXES_PER_FRAME
from labeler.cli import main
from tests.labeler_helpers import box, labeler_client, save_body
from tests.recording_helpers import write_episode

FRAMES = 6
EP = "/api/recordings/ep.mcap"


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    recordings = tmp_path / "recordings"
    recordings.mkdir()
    write_episode(recordings, "ep", range(FRAMES))
    write_episode(tmp_path, "outside", range(3))
    return recordings


def folder_state(folder: Path) -> dict[str, bytes | str]:
    """Every entry under the folder: a file's bytes, a link's target, a directory's mark;
    the label database left out (reads may checkpoint it)."""
    state: dict[str, bytes | str] = {}
    for path in sorted(folder.rglob("*")):
        name = os.fsencode(path.relative_to(folder)).decode("utf-8", "replace")
        if "avil_labels" in name:
            continue
        if path.is_symlink():
            state[name] = f"link to {os.readlink(path)}"
        elif path.is_dir():
            state[name] = "folder"
        else:
            state[name] = path.read_bytes()
    return state


BAD_ENTRIES = {
    "outside.mcap": "a link to a file outside the recordings folder",
    "dangling.mcap": "a link to a file that does not exist",
    "folder.mcap": "not a file",
    "loop.mcap": "a link loop",
}


def make_bad_entry(folder: Path, name: str) -> None:
    if name == "outside.mcap":
        (folder / name).symlink_to(folder.parent / "outside.mcap")
    elif name == "dangling.mcap":
        (folder / name).symlink_to(folder / "gone.mcap")
    elif name == "folder.mcap":
        (folder / name).mkdir()
    elif name == "loop.mcap":
        (folder / name).symlink_to(folder / name)


@pytest.mark.parametrize("name", sorted(BAD_ENTRIES))
def test_a_bad_entry_is_listed_as_unreadable_and_the_rest_as_usual(folder: Path, name: str) -> None:
    make_bad_entry(folder, name)
    reason = BAD_ENTRIES[name]
    before = folder_state(folder)
    with labeler_client(folder) as client:
        response = client.get("/api/recordings")
        assert response.status_code == 200, response.text
        listing = {row["name"]: row for row in response.json()["recordings"]}
        assert sorted(listing) == sorted(["ep.mcap", name])
        assert listing[name]["problem"] == reason
        assert listing[name]["frame_count"] == 0 and listing[name]["bowl"] is None
        assert not listing[name]["recoverable"]
        assert listing["ep.mcap"]["problem"] is None
        assert listing["ep.mcap"]["frame_count"] == FRAMES
        for path in ("annotations", "frames/0.jpg", "frames/0/mask.png"):
            refused = client.get(f"/api/recordings/{name}/{path}")
            assert refused.status_code == 404, (path, refused.text)
            assert reason in refused.json()["detail"]
        assert client.post("/api/recover", json={"name": name}).status_code == 404
    assert folder_state(folder) == before


def test_a_file_name_that_is_not_utf8_is_listed_as_unreadable(folder: Path) -> None:
    (folder / os.fsdecode(b"caf\xe9.mcap")).write_bytes((folder / "ep.mcap").read_bytes())
    with labeler_client(folder) as client:
        response = client.get("/api/recordings")
        assert response.status_code == 200, response.text
        listing = {row["name"]: row for row in response.json()["recordings"]}
    assert listing["caf\ufffd.mcap"]["problem"] == "the file name is not UTF-8"
    assert listing["ep.mcap"]["frame_count"] == FRAMES


@pytest.mark.parametrize("name", ["a" * 256 + ".mcap", "a" * 300 + "/ep.mcap", "é" * 200 + ".mcap"])
def test_a_path_segment_too_long_for_the_file_system_is_a_404(folder: Path, name: str) -> None:
    before = folder_state(folder)
    with labeler_client(folder) as client:
        for method, path, body in [
            ("GET", "annotations", None),
            ("GET", "frames/0.jpg", None),
            ("GET", "frames/0/mask.png", None),
            ("PUT", "frames/0", save_body([], 0)),
            ("POST", "fill", {}),
            ("POST", "preannotate", {}),
        ]:
            response = client.request(method, f"/api/recordings/{name}/{path}", json=body)
            assert response.status_code == 404, (path, response.text)
            assert "File name too long" in response.json()["detail"]
        assert client.post("/api/recover", json={"name": name[:1000]}).status_code == 404
    assert folder_state(folder) == before


@pytest.mark.parametrize("index", [-1, -FRAMES, -FRAMES - 1, FRAMES, 10**30])
def test_a_frame_index_outside_the_recording_is_a_404(folder: Path, index: int) -> None:
    with labeler_client(folder) as client:
        for path in (f"frames/{index}.jpg", f"frames/{index}/mask.png"):
            response = client.get(f"{EP}/{path}")
            assert response.status_code == 404, (path, response.status_code)
            assert response.json()["detail"] == f"ep.mcap has no frame {index}"
        saved = client.put(f"{EP}/frames/{index}", json=save_body([box(1, 1, 5, 5)], 0))
        assert saved.status_code == 404
        assert client.get(f"{EP}/annotations").json()["frames"] == {}
        assert client.get(f"{EP}/frames/{FRAMES - 1}.jpg").status_code == 200


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("verified", "yes"),
        ("verified", 1),
        ("verified", "true"),
        ("base_version", "0"),
        ("base_version", 0.0),
        ("base_version", True),
        ("boxes", [box("1", 1, 5, 5)]),
        ("boxes", [box(True, 1, 5, 5)]),
        ("boxes", [box(1, 1, 5, 5, class_name=7)]),
        ("boxes", [box(1, 1, 5, 5, source=1)]),
        ("boxes", {"0": box(1, 1, 5, 5)}),
    ],
)
def test_api_fields_take_their_own_json_type_only(folder: Path, field: str, value: object) -> None:
    body = {**save_body([box(1, 1, 5, 5)], 0), field: value}
    with labeler_client(folder) as client:
        response = client.put(f"{EP}/frames/0", json=body)
        assert response.status_code == 422, response.text
        detail = response.json()["detail"]
        assert isinstance(detail, str) and "\n" not in detail and f"body.{field}" in detail
        verify = client.post(f"{EP}/verify", json={"first": 0, "last": "2"})
        assert verify.status_code == 422
        classes = client.put("/api/classes", json={"classes": "bowl"})
        assert classes.status_code == 422
        export = client.post("/api/export", json={"format": "voc", "verified_only": "no"})
        assert export.status_code == 422
        assert client.get(f"{EP}/annotations").json()["frames"] == {}
        assert client.put(f"{EP}/frames/0", json=save_body([box(1, 1, 5, 5)], 0)).status_code == 200


@pytest.mark.parametrize(
    "raw",
    [
        b'{"boxes": [], "verified": false, "base_version": NaN}',
        b'{"boxes": [{"x_min": Infinity, "y_min": 1, "x_max": 5, "y_max": 5, '
        b'"class_name": "bowl", "source": "hand"}], "verified": false, "base_version": 0}',
        b'{"boxes": [], "verified": false, "base_version": 0, "\\ud800": NaN}',
        b'{"boxes": [], "verified": "\\ud800", "base_version": 0}',
        b'{"boxes": [], "verified": false, "base_version": 0, "extra": -Infinity}',
    ],
)
def test_values_json_cannot_carry_back_are_a_one_line_422(folder: Path, raw: bytes) -> None:
    with labeler_client(folder) as client:
        response = client.put(
            f"{EP}/frames/0", content=raw, headers={"Content-Type": "application/json"}
        )
        assert response.status_code == 422, response.text
        assert "\n" not in response.json()["detail"]
        assert client.get(f"{EP}/annotations").json()["frames"] == {}


VOC = """<annotation>
  <filename>{filename}</filename>
  <size><width>{width}</width><height>240</height><depth>3</depth></size>
  {objects}
</annotation>"""
OBJECT = """<object><name>{name}</name><bndbox>
  <xmin>{xmin}</xmin><ymin>1</ymin><xmax>60</xmax><ymax>50</ymax></bndbox></object>"""


def voc(
    filename: str = "ep_000001.jpg",
    width: str = "320",
    objects: int = 1,
    name: str = "bowl",
    xmin: str = "1",
) -> str:
    object_xml = OBJECT.format(name=name, xmin=xmin)
    return VOC.format(filename=filename, width=width, objects=object_xml * objects)


def import_documents(client, documents: dict[str, str]):
    body = {"documents": [{"name": n, "xml": x} for n, x in documents.items()]}
    return client.post("/api/import/voc", json=body)


@pytest.mark.parametrize(
    ("document", "problem"),
    [
        (voc(width="nan"), "<size/width> is not a finite number: 'nan'"),
        (voc(width="inf"), "<size/width> is not a finite number: 'inf'"),
        (voc(width="-Infinity"), "<size/width> is not a finite number: '-Infinity'"),
        (voc(xmin="NaN"), "<xmin> is not a finite number: 'NaN'"),
        (voc(xmin="1e999"), "<xmin> is not a finite number: '1e999'"),
        (
            voc(objects=MAX_BOXES_PER_FRAME + 1),
            f"{MAX_BOXES_PER_FRAME + 1} objects, more than the {MAX_BOXES_PER_FRAME} a frame",
        ),
        (voc(objects=5000), "5000 objects, more than the 100 a frame holds"),
        (voc(filename="ep_" + "9" * 5000 + ".jpg"), "is not named <recording>_<frame>.jpg"),
        (voc(filename="a" * 300 + "_000001.jpg"), "File name too long"),
        (voc(name="\x7f"), "unknown class '\\x7f'"),
    ],
)
def test_a_bad_voc_document_is_refused_in_one_line_and_nothing_imported(
    folder: Path, document: str, problem: str
) -> None:
    with labeler_client(folder) as client:
        response = import_documents(client, {"bad.xml": document, "good.xml": voc("ep_000002.jpg")})
        assert response.status_code == 422, response.text
        problems = response.json()["problems"]
        assert len(problems) == 1 and problems[0].startswith("bad.xml: ")
        assert problem in problems[0] and "\n" not in problems[0]
        assert client.get(f"{EP}/annotations").json()["frames"] == {}
        within_cap = import_documents(client, {"ok.xml": voc(objects=MAX_BOXES_PER_FRAME)})
        assert within_cap.json() == {"imported_frames": 1, "problems": []}


def test_voc_files_are_read_in_the_encoding_they_declare(
    folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """UTF-16 with a byte order mark and Latin-1 with its declaration are XML and import; a
    Latin-1 byte in a file that declares nothing (so UTF-8) is a one-line refusal."""
    with labeler_client(folder) as client:
        assert client.put("/api/classes", json={"classes": ["bowl", "café"]}).status_code == 200
    voc_folder = tmp_path / "voc"
    voc_folder.mkdir()
    (voc_folder / "a.xml").write_bytes(voc("ep_000001.jpg", name="café").encode("utf-16"))
    declared = '<?xml version="1.0" encoding="ISO-8859-1"?>' + voc("ep_000002.jpg", name="café")
    (voc_folder / "b.xml").write_bytes(declared.encode("latin-1"))
    undeclared = voc_folder / "c.xml"
    undeclared.write_bytes(voc("ep_000003.jpg", name="café").encode("latin-1"))
    with pytest.raises(SystemExit) as exit_info:
        main([str(folder), "--import-voc", str(voc_folder)])
    assert exit_info.value.code == 2
    error = capsys.readouterr().err.splitlines()
    assert error[0].startswith("c.xml: not well-formed XML: not well-formed (invalid token)")
    assert error[1].endswith("nothing imported (1 problems)") and len(error) == 2
    undeclared.unlink()
    main([str(folder), "--import-voc", str(voc_folder)])
    assert "imported 2 frames" in capsys.readouterr().out
    with labeler_client(folder) as client:
        frames = client.get(f"{EP}/annotations").json()["frames"]
    assert {index: [b["class_name"] for b in f["boxes"]] for index, f in frames.items()} == {
        "1": ["café"],
        "2": ["café"],
    }


def test_an_unreadable_entry_of_a_voc_folder_stops_the_import_in_one_line(
    folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    voc_folder = tmp_path / "voc"
    voc_folder.mkdir()
    (voc_folder / "good.xml").write_text(voc())
    (voc_folder / "x.xml").mkdir()
    (voc_folder / "gone.xml").symlink_to(tmp_path / "missing.xml")
    with pytest.raises(SystemExit) as exit_info:
        main([str(folder), "--import-voc", str(voc_folder)])
    assert exit_info.value.code == 2
    error = capsys.readouterr().err
    assert len(error.splitlines()) == 1 and "Traceback" not in error
    assert "nothing imported" in error
    assert "gone.xml: No such file or directory" in error and "x.xml: Is a directory" in error
    with labeler_client(folder) as client:
        assert client.get(f"{EP}/annotations").json()["frames"] == {}


def export_voc(client) -> Path:
    response = client.post("/api/export", json={"format": "voc"})
    assert response.status_code == 200, response.text
    return Path(response.json()["folder"])


def test_recording_names_with_underscores_and_folders_round_trip_through_voc(
    tmp_path: Path,
) -> None:
    """`my__ep.mcap`, `my/ep.mcap`, `50%/ep.mcap` and `my_/_ep.mcap` export to four names
    that import back onto their own recording."""
    folder = tmp_path / "recordings"
    names = ["my__ep.mcap", "my/ep.mcap", "50%/ep.mcap", "my_/_ep.mcap", "ep_000001.mcap"]
    for number, name in enumerate(names):
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        write_episode((folder / name).parent, Path(name).stem, range(3 + number))
    with labeler_client(folder) as client:
        for number, name in enumerate(names):
            labeled = save_body([box(1, 1, 10 + number, 10 + number)], 0)
            assert client.put(f"/api/recordings/{name}/frames/2", json=labeled).status_code == 200
        exported = export_voc(client)
    documents = {path.name: path.read_text() for path in sorted(exported.glob("*.xml"))}
    assert len(documents) == len(names)
    (folder / "avil_labels.sqlite").unlink()
    with labeler_client(folder) as client:
        response = import_documents(client, documents)
        assert response.json() == {"imported_frames": len(names), "problems": []}
        for number, name in enumerate(names):
            frames = client.get(f"/api/recordings/{name}/annotations").json()["frames"]
            assert frames["2"]["boxes"][0]["x_max"] == 10 + number, name


def test_names_of_older_exports_are_read_when_they_name_one_recording(tmp_path: Path) -> None:
    """Older exports wrote `/` as `__`: `my__ep_000001.jpg` reads as `my/ep.mcap` or
    `my__ep.mcap`, whichever exists, and is refused when both do."""
    folder = tmp_path / "recordings"
    (folder / "my").mkdir(parents=True)
    write_episode(folder / "my", "ep", range(3))
    with labeler_client(folder) as client:
        response = import_documents(client, {"old.xml": voc("my__ep_000001.jpg")})
        assert response.json() == {"imported_frames": 1, "problems": []}
        assert "1" in client.get("/api/recordings/my/ep.mcap/annotations").json()["frames"]
        write_episode(folder, "my__ep", range(3))
        response = import_documents(client, {"old.xml": voc("my__ep_000002.jpg")})
        assert response.status_code == 422
        [problem] = response.json()["problems"]
        assert "ambiguous: names both 'my__ep.mcap' and 'my/ep.mcap'" in problem
