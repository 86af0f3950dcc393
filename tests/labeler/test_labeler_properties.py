"""Property-based tests (Hypothesis) of the labeler's untrusted inputs, through the real app
over a real recording and SQLite: random VOC documents never give a 500 and change the
labels only when the whole import is valid; random save bodies never give a 500 and change
nothing unless accepted."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from labeler.frame_source import FrameSource
from labeler.sqlite_store import SqliteLabelStore, default_db_path
from labeler.voc_import import VocDocument, import_voc
from tests.labeler_helpers import labeler_client
from tests.recording_helpers import write_episode

FRAMES = 5
WIDTH_PX, HEIGHT_PX = 320, 240
EP = "/api/recordings/ep.mcap"
PROPERTY_SETTINGS = settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# text XML can carry (voc_texts puts in what it cannot, now and then)
texts = st.one_of(
    st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=8),
    st.text(st.characters(blacklist_categories=("Cs", "Cc", "Cn")), max_size=8),
)


def now_and_then(draw: st.DrawFn, one_in: int) -> bool:
    """True about once in `one_in` draws (at a middle value: Hypothesis favours the ends)."""
    return draw(st.integers(0, one_in - 1)) == one_in // 2


numbers = st.one_of(
    st.integers(-5, WIDTH_PX + 20).map(str),
    st.integers(-5, WIDTH_PX + 20).map(str),
    st.sampled_from([str(WIDTH_PX), str(HEIGHT_PX)]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["nan", "inf", "-inf", "1e999", "", " 12 ", "0x10", "1_0", "½"]),
    texts,
)
file_names = st.one_of(
    st.integers(-2, FRAMES + 2).map(lambda index: f"ep_{index:06d}.jpg"),
    st.integers(-2, FRAMES + 2).map(lambda index: f"ep_{index:06d}.jpg"),
    st.sampled_from(["ep_1.jpg", "ep__000001.jpg", "ep%2F_000001.jpg", "../ep_000001.jpg"]),
    st.sampled_from(["ep_" + "9" * 5000 + ".jpg", "e" * 300 + "_000001.jpg"]),
    texts.map(lambda stem: f"{stem}_000001.jpg"),
    texts,
)
class_names = st.one_of(st.sampled_from(["bowl", "cup", "Bowl", " bowl "]), texts)
# (the XML declaration's encoding, or None, and the codec the file is written in)
ENCODINGS = [
    (None, "utf-8"),
    (None, "utf-16"),
    (None, "latin-1"),
    ("ISO-8859-1", "latin-1"),
    ("UTF-16", "utf-16"),
    ("shift_jis", "shift_jis"),
    ("no-such-encoding", "utf-8"),
]


@st.composite
def voc_objects(draw: st.DrawFn) -> str:
    """An `<object>`: a box inside the image half the time, random coordinates otherwise."""
    if draw(st.booleans()):
        x_min, x_max = sorted(draw(st.lists(st.integers(1, WIDTH_PX), min_size=2, max_size=2)))
        y_min, y_max = sorted(draw(st.lists(st.integers(1, HEIGHT_PX), min_size=2, max_size=2)))
        values = [str(value) for value in (x_min, y_min, x_max, y_max)]
    else:
        values = [draw(numbers) for _ in range(4)]
    tags = ("xmin", "ymin", "xmax", "ymax")
    coordinates = [
        f"<{tag}>{escape(value)}</{tag}>" for tag, value in zip(tags, values, strict=True)
    ]
    bndbox = "" if now_and_then(draw, 10) else f"<bndbox>{''.join(coordinates)}</bndbox>"
    return f"<object><name>{escape(draw(class_names))}</name>{bndbox}</object>"


@st.composite
def voc_texts(draw: st.DrawFn) -> str:
    """A VOC document with random field values: mostly well-formed, sometimes cut short,
    sometimes with an element left out, sometimes not VOC at all."""
    if now_and_then(draw, 10):
        return draw(st.text(max_size=200))
    size = f"<size><width>{escape(draw(numbers))}</width><height>{escape(draw(numbers))}"
    size += "</height><depth>3</depth></size>"
    if draw(st.booleans()):
        size = f"<size><width>{WIDTH_PX}</width><height>{HEIGHT_PX}</height></size>"
    filename = f"<filename>{escape(draw(file_names))}</filename>"
    objects = draw(st.lists(voc_objects(), max_size=4))
    if now_and_then(draw, 20):
        objects *= 40  # past the boxes a frame holds, with a box or two
    parts = [filename, size, *objects]
    if now_and_then(draw, 10):
        parts.pop(draw(st.integers(0, len(parts) - 1)))
    verified = draw(st.sampled_from(["", ' verified="yes"', ' verified="no"']))
    text = f"<annotation{verified}>{''.join(parts)}</annotation>"
    if now_and_then(draw, 10):
        text = text[: draw(st.integers(0, len(text)))]
    if now_and_then(draw, 10):
        at = draw(st.integers(0, len(text)))
        text = (
            text[:at] + draw(st.sampled_from(["\x00", "\x1b", "\ud800", "\ufffe", "&"])) + text[at:]
        )
    return text


@st.composite
def voc_files(draw: st.DrawFn) -> bytes:
    """The bytes of a VOC file: a VOC text in some encoding, declared or not, now and then
    with a few bytes flipped."""
    text = draw(voc_texts())
    declared, codec = draw(st.sampled_from(ENCODINGS))
    if declared is not None:
        text = f'<?xml version="1.0" encoding="{declared}"?>{text}'
    data = bytearray(text.encode(codec, errors="replace"))
    if data and now_and_then(draw, 4):
        for _ in range(draw(st.integers(1, 3))):
            data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
    return bytes(data)


def saved_frames(client) -> dict[str, Any]:
    return client.get(f"{EP}/annotations").json()["frames"]


def test_random_voc_documents_never_give_a_500_and_import_all_or_nothing(tmp_path: Path) -> None:
    write_episode(tmp_path, "ep", range(FRAMES))
    with labeler_client(tmp_path) as client:
        assert client.put("/api/classes", json={"classes": ["bowl", "cup"]}).status_code == 200

        @PROPERTY_SETTINGS
        @given(st.lists(voc_texts(), min_size=1, max_size=3))
        def import_documents(texts: list[str]) -> None:
            before = saved_frames(client)
            documents = [{"name": f"{n}.xml", "xml": t} for n, t in enumerate(texts)]
            raw = json.dumps({"documents": documents}).encode()  # ASCII: surrogates escaped
            response = client.post(
                "/api/import/voc", content=raw, headers={"Content-Type": "application/json"}
            )
            assert response.status_code in (200, 422), response.text
            answer = response.json()
            assert all("\n" not in problem for problem in answer["problems"])
            if response.status_code == 422:
                assert answer["imported_frames"] == 0 and answer["problems"]
                assert saved_frames(client) == before
            else:
                assert answer == {"imported_frames": len(texts), "problems": []}
                after = saved_frames(client)
                assert len(after) >= len(before) and after != before

        import_documents()


def test_random_voc_files_never_raise_and_import_all_or_nothing(tmp_path: Path) -> None:
    write_episode(tmp_path, "ep", range(FRAMES))
    frames = FrameSource()
    try:
        with SqliteLabelStore(default_db_path(tmp_path)) as store:

            @PROPERTY_SETTINGS
            @given(st.lists(voc_files(), min_size=1, max_size=3))
            def import_files(files: list[bytes]) -> None:
                before = store.frames("ep.mcap")
                documents = [VocDocument(f"{n}.xml", data) for n, data in enumerate(files)]
                report = import_voc(tmp_path, store, frames, documents)
                assert all("\n" not in problem for problem in report.problems)
                if report.problems:
                    assert report.imported_frames == 0
                    assert store.frames("ep.mcap") == before
                else:
                    assert report.imported_frames == len(files)

            import_files()
    finally:
        frames.close()


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=10),
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=10), children, max_size=4)
    ),
    max_leaves=12,
)
coordinates = st.one_of(st.floats(-10, WIDTH_PX + 10), st.integers(-10, WIDTH_PX + 10), json_values)


@st.composite
def box_values(draw: st.DrawFn) -> Any:
    if now_and_then(draw, 10):
        return draw(json_values)
    values: dict[str, Any] = {
        key: draw(coordinates) for key in ("x_min", "y_min", "x_max", "y_max")
    }
    values["class_name"] = draw(st.one_of(class_names, json_values))
    values["source"] = draw(st.one_of(st.sampled_from(["hand", "pre", "magic"]), json_values))
    if now_and_then(draw, 10):
        values.pop(draw(st.sampled_from(sorted(values))))
    return values


@st.composite
def save_bodies(draw: st.DrawFn) -> Any:
    """A save body: random JSON, or the save's fields with random values, a field left out
    or one added."""
    if now_and_then(draw, 10):
        return draw(json_values)
    body: dict[str, Any] = {
        "boxes": draw(st.one_of(st.lists(box_values(), max_size=4), json_values)),
        "verified": draw(st.one_of(st.booleans(), json_values)),
        "base_version": draw(st.one_of(st.integers(0, 3), json_values)),
    }
    if now_and_then(draw, 10):
        body.pop(draw(st.sampled_from(sorted(body))))
    if now_and_then(draw, 10):
        body[draw(st.text(max_size=10))] = draw(json_values)
    return body


def test_random_save_bodies_never_give_a_500(tmp_path: Path) -> None:
    write_episode(tmp_path, "ep", range(FRAMES))
    with labeler_client(tmp_path) as client:

        @PROPERTY_SETTINGS
        @given(st.integers(-2, FRAMES + 1), save_bodies())
        def save(index: int, body: Any) -> None:
            before = saved_frames(client)
            raw = json.dumps(body, allow_nan=True).encode()  # ASCII: lone surrogates escaped
            response = client.put(
                f"{EP}/frames/{index}", content=raw, headers={"Content-Type": "application/json"}
            )
            assert response.status_code in (200, 404, 409, 422), response.text
            if response.status_code == 200:
                assert saved_frames(client)[str(index)] == response.json()
            else:
                assert isinstance(response.json()["detail"], str)
                assert saved_frames(client) == before

        save()
