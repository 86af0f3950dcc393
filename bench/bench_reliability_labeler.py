"""Labeler reliability: each class of bad input fed to the real app, counted.

    .venv/bin/python bench/bench_reliability_labeler.py [--inputs 200] [--seed 0]

Writes a small recordings folder (camera and joints only, as a real station records), serves
the labeler on it with uvicorn on a loopback port, and sends each class of bad input over
HTTP: foreign Host headers, foreign and other-scheme Origins, wrong, repeated and non-ASCII
tokens, bad entries in the folder, path segments too long for the file system, frame indices
outside the recording, random VOC documents and random save bodies, and VOC folders with
unreadable files to `avil-label --import-voc`. Per class it prints the inputs tried, how many
were refused as they must be (the expected 4xx, or listed as unreadable with the rest of the
folder as usual), how many answered 500, and how many got another answer; then the round
trip of recording names through a VOC export and import. A refusal counts only when it
changed nothing: the labels are compared before and after each refused save or import, the
folder before and after each listing and the long names. The figure comes last.
"""

from __future__ import annotations

import argparse
import contextlib
import http.client
import io
import json
import os
import random
import socket
import string
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np
import uvicorn

from collector.recording import contract
from collector.recording.types import CameraIntrinsics
from collector.recording.writer import EpisodeWriter, EpisodeWriterConfig
from labeler.app import create_app
from labeler.cli import main as avil_label
from labeler.config import LabelerConfig
from labeler.security import token_cookie_name

HOST = "127.0.0.1"
FRAMES = 8
WIDTH_PX, HEIGHT_PX = 160, 120
TOKEN = "0123456789abcdef0123"
SCENE = {
    contract.SCENE_KEY_BOWL: "PS",
    contract.SCENE_KEY_FOOD: "liquid",
    contract.SCENE_KEY_POSITION: "P2",
}


@dataclass
class Tally:
    """What one class of input got."""

    tried: int = 0
    refused: int = 0  # the answer it must get
    valid: int = 0  # a random input that came out valid, and was accepted
    server_errors: int = 0  # 500s
    other: list[str] = field(default_factory=list)  # any other answer, described

    def count(self, refused: bool, status: int, what: str) -> None:
        self.tried += 1
        if status >= 500:
            self.server_errors += 1
        elif refused:
            self.refused += 1
        else:
            self.other.append(f"{what}: {status}")


def write_recording(folder: Path, name: str) -> Path:
    config = EpisodeWriterConfig(
        folder=folder,
        name=name,
        operator="bench",
        scene_config=SCENE,
        camera=CameraIntrinsics(WIDTH_PX, HEIGHT_PX, 150.0, 150.0, 79.5, 59.5),
        ground_truth_topics=(),
        log_time_start_ns=0,
    )
    rgb = np.full((HEIGHT_PX, WIDTH_PX, 3), 90, np.uint8)
    with EpisodeWriter(config) as writer:
        for index in range(FRAMES):
            writer.write_frame(index, rgb=rgb, joint_positions_rad=np.zeros(contract.JOINT_COUNT))
        return writer.close(None)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind((HOST, 0))
        return probe.getsockname()[1]


@contextlib.contextmanager
def served(config: LabelerConfig) -> Iterator[None]:
    server = uvicorn.Server(
        uvicorn.Config(create_app(config), host=config.host, port=config.port, log_level="critical")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    while not server.started:
        if not thread.is_alive():
            raise RuntimeError("uvicorn did not start")
        time.sleep(0.02)
    try:
        yield
    finally:
        server.should_exit = True
        thread.join(timeout=10)


class Client:
    """Raw HTTP requests to the served app, one connection each."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.host = f"{HOST}:{port}"

    def send(
        self,
        method: str,
        path: str,
        headers: list[tuple[str, str | bytes]] | None = None,
        body: bytes | None = None,
        host: str | bytes | None = None,
        token: bool = True,
    ) -> tuple[int, bytes]:
        connection = http.client.HTTPConnection(HOST, self.port, timeout=30)
        try:
            connection.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
            connection.putheader("Host", self.host if host is None else host)
            if token:
                connection.putheader("X-Avil-Token", TOKEN)
            for name, value in headers or []:
                connection.putheader(name, value)
            if body is not None:
                connection.putheader("Content-Type", "application/json")
                connection.putheader("Content-Length", str(len(body)))
            connection.endheaders(body)
            response = connection.getresponse()
            return response.status, response.read()
        finally:
            connection.close()

    def json(self, method: str, path: str, value: Any) -> tuple[int, Any]:
        status, body = self.send(method, path, body=json.dumps(value, allow_nan=True).encode())
        return status, json.loads(body) if body else None


def folder_state(folder: Path) -> dict[str, str]:
    """Every entry under the folder, the label database and exports left out."""
    state = {}
    for path in sorted(folder.rglob("*")):
        name = os.fsencode(path.relative_to(folder)).decode("utf-8", "replace")
        if name.startswith(("avil_labels", "exports")):
            continue
        if path.is_symlink():
            state[name] = f"link {os.readlink(path)}"
        elif path.is_dir():
            state[name] = "folder"
        else:
            state[name] = f"{path.stat().st_size} {path.stat().st_mtime_ns}"
    return state


def random_text(rng: random.Random, size: int) -> str:
    """Printable text on one line, some of it not ASCII."""
    alphabet = string.ascii_letters + string.digits + string.punctuation + " éß√€\u200b\ufeff"
    return "".join(rng.choice(alphabet) for _ in range(size))


def bench_hosts(client: Client, rng: random.Random, inputs: int) -> Tally:
    tally = Tally()
    port = client.port
    hosts = [f"evil.example:{port}", f"127.0.0.1:{port + 1}", f"127.0.0.1.nip.io:{port}", ""]
    hosts += [f"{HOST}:{port}, evil.example", f"[::1]:{port}", "localhost:0"]
    while len(hosts) < inputs:
        hosts.append(f"{random_text(rng, rng.randint(1, 20))}:{rng.choice([port, 80, 8080])}")
    for host in hosts:
        status, _body = client.send("GET", "/api/classes", host=host.encode("utf-8"))
        tally.count(status == 400, status, f"Host {host!r}")
    return tally


def bench_origins(client: Client, rng: random.Random, inputs: int) -> Tally:
    tally = Tally()
    port = client.port
    origins = [f"https://{HOST}:{port}", f"ws://{HOST}:{port}", f"http://{HOST}:{port}/", "null"]
    origins += [f"http://evil.example:{port}", f"http://{HOST}:{port + 1}", f"{HOST}:{port}"]
    while len(origins) < inputs:
        scheme = rng.choice(["http", "https", "file", "chrome-extension", ""])
        origins.append(f"{scheme}://{random_text(rng, rng.randint(0, 20))}")
    for origin in origins:
        body = json.dumps({"classes": ["bowl"]}).encode()
        headers: list[tuple[str, str | bytes]] = [("Origin", origin.encode("utf-8"))]
        status, _body = client.send("PUT", "/api/classes", headers, body)
        tally.count(status == 403, status, f"Origin {origin!r}")
    return tally


def bench_tokens(client: Client, rng: random.Random, inputs: int) -> Tally:
    tally = Tally()
    cookie = token_cookie_name(client.port)
    cases: list[tuple[str, list[tuple[str, str | bytes]]]] = [
        ("/api/classes?token=%C3%A9", []),
        (f"/api/classes?token=wrong&token={TOKEN}", []),
        (f"/api/classes?token={TOKEN}&token={TOKEN}", []),
        ("/api/classes", [("X-Avil-Token", b"\xe9")]),
        ("/api/classes", [("Cookie", f"{cookie}={TOKEN}; {cookie}=other")]),
        (f"/api/classes?token={TOKEN}", [("X-Avil-Token", TOKEN[::-1])]),
    ]
    while len(cases) < inputs:
        wrong = bytes(rng.randrange(256) for _ in range(rng.randint(0, 24)))
        place = rng.choice(["query", "header", "cookie", "two"])
        if place == "query":
            quoted = "".join(f"%{byte:02X}" for byte in wrong)
            cases.append((f"/api/classes?token={quoted}", []))
        elif place == "header":
            value = bytes(b for b in wrong if b >= 0x20 and b != 0x7F)  # valid in HTTP
            cases.append(("/api/classes", [("X-Avil-Token", value)]))
        elif place == "cookie":
            value = bytes(b for b in wrong if b > 0x20 and b not in b";\x7f")
            cases.append(("/api/classes", [("Cookie", cookie.encode() + b"=" + value)]))
        else:
            cases.append((f"/api/classes?token={TOKEN}", [("X-Avil-Token", wrong.hex() or "x")]))
    for path, headers in cases:
        status, _body = client.send("GET", path, headers, token=False)
        tally.count(status == 401, status, f"token {path} {headers}")
    return tally


BAD_ENTRIES: dict[str, Callable[[Path, str], None]] = {
    "link out of the folder": lambda folder, name: (folder / name).symlink_to(
        folder.parent / "outside.mcap"
    ),
    "dangling link": lambda folder, name: (folder / name).symlink_to(folder / "gone.mcap"),
    "directory": lambda folder, name: (folder / name).mkdir(),
    "link loop": lambda folder, name: (folder / name).symlink_to(folder / name),
    "name not UTF-8": lambda folder, name: (
        folder / os.fsdecode(b"\xff" + name.encode())
    ).write_bytes((folder / "ep.mcap").read_bytes()),
}


def bench_folder_entries(client: Client, folder: Path) -> dict[str, Tally]:
    tallies = {}
    for kind, make in BAD_ENTRIES.items():
        tally = Tally()
        for number in range(3):
            name = f"bad{number}.mcap"
            make(folder, name)
            before = folder_state(folder)
            status, body = client.send("GET", "/api/recordings")
            if status == 200 and folder_state(folder) == before:
                rows = {row["name"]: row for row in json.loads(body)["recordings"]}
                bad = [row for row in rows.values() if row["name"].endswith(name)]
                listed = len(bad) == 1 and bad[0]["problem"] and bad[0]["frame_count"] == 0
                refused = bool(listed) and rows["ep.mcap"]["frame_count"] == FRAMES
            else:
                refused = False
            tally.count(refused, status, f"{kind} {name}")
        for entry in folder.iterdir():
            if entry.name.endswith(".mcap") and b"bad" in os.fsencode(entry.name):
                if entry.is_dir() and not entry.is_symlink():
                    entry.rmdir()
                else:
                    entry.unlink()
        tallies[kind] = tally
    return tallies


def bench_long_names(client: Client, folder: Path, rng: random.Random, inputs: int) -> Tally:
    tally = Tally()
    before = folder_state(folder)
    for _ in range(inputs):
        segment = rng.choice("abé") * rng.randint(256, 3000)
        name = rng.choice([f"{segment}.mcap", f"{segment}/ep.mcap", f"ep/{segment}.mcap"])
        route = rng.choice(["annotations", "frames/0.jpg", "frames/0/mask.png"])
        status, _body = client.send("GET", f"/api/recordings/{quote(name)}/{route}")
        tally.count(status == 404, status, f"long name {len(name)} {route}")
    assert folder_state(folder) == before
    return tally


def bench_frame_indices(client: Client, rng: random.Random, inputs: int) -> Tally:
    tally = Tally()
    indices = [-1, -FRAMES, -FRAMES - 1, FRAMES, 10**30, -(10**30)]
    while len(indices) < inputs:
        magnitude = rng.randint(FRAMES, 10 ** rng.randint(1, 25))
        indices.append(-magnitude if rng.random() < 0.5 else magnitude)
    for index in indices:
        route = rng.choice([f"frames/{index}.jpg", f"frames/{index}/mask.png"])
        status, _body = client.send("GET", f"/api/recordings/ep.mcap/{route}")
        tally.count(status == 404, status, f"frame {index}")
    return tally


VALID_VOC = (
    "<annotation><filename>ep_000001.jpg</filename><size><width>160</width>"
    "<height>120</height><depth>3</depth></size><object><name>bowl</name><bndbox>"
    "<xmin>1</xmin><ymin>1</ymin><xmax>40</xmax><ymax>30</ymax></bndbox></object></annotation>"
)
VOC_FIELD_VALUES = ["nan", "inf", "-inf", "1e999", "", "x", "-5", "9" * 400, "1_0", "&amp;"]


def mutated_voc(rng: random.Random) -> str:
    """The valid document with one field replaced, cut short, a byte changed, an element
    dropped, its objects multiplied past what a frame holds, or its file name changed."""
    kind = rng.choice(["field", "cut", "char", "drop", "objects", "filename", "garbage"])
    if kind == "field":
        tags = ["width", "height", "xmin", "ymin", "xmax", "ymax", "name"]
        tag = rng.choice(tags)
        start = VALID_VOC.index(f"<{tag}>") + len(tag) + 2
        end = VALID_VOC.index(f"</{tag}>")
        value = rng.choice([*VOC_FIELD_VALUES, random_text(rng, 6)])
        return VALID_VOC[:start] + value + VALID_VOC[end:]
    if kind == "cut":
        return VALID_VOC[: rng.randrange(len(VALID_VOC))]
    if kind == "char":
        at = rng.randrange(len(VALID_VOC))
        return VALID_VOC[:at] + rng.choice(["\x00", "\ud800", "<", "&", "\ufffe"]) + VALID_VOC[at:]
    if kind == "drop":
        tag = rng.choice(["filename", "size", "bndbox", "name", "width"])
        start, end = VALID_VOC.index(f"<{tag}>"), VALID_VOC.index(f"</{tag}>") + len(tag) + 3
        return VALID_VOC[:start] + VALID_VOC[end:]
    if kind == "objects":
        start, end = VALID_VOC.index("<object>"), VALID_VOC.index("</annotation>")
        return VALID_VOC[:start] + VALID_VOC[start:end] * rng.randint(101, 5000) + VALID_VOC[end:]
    if kind == "filename":
        names = ["ep_1.jpg", "ep_000099.jpg", "../ep_000001.jpg", "ep_" + "9" * 5000 + ".jpg"]
        names += ["e" * 300 + "_000001.jpg", random_text(rng, 12) + "_000001.jpg"]
        name = rng.choice(names)
        return VALID_VOC.replace("ep_000001.jpg", name)
    return random_text(rng, rng.randint(0, 200))


def bench_voc_documents(client: Client, rng: random.Random, inputs: int) -> Tally:
    tally = Tally()
    for _ in range(inputs):
        document = mutated_voc(rng)
        _status, before = client.json("GET", "/api/recordings/ep.mcap/annotations", None)
        body = {"documents": [{"name": "bad.xml", "xml": document}]}
        status, answer = client.json("POST", "/api/import/voc", body)
        _status, after = client.json("GET", "/api/recordings/ep.mcap/annotations", None)
        unchanged = before["frames"] == after["frames"]
        one_line = status == 422 and all("\n" not in p for p in answer["problems"])
        if status == 200:  # a mutation that left a valid document: accepted, as it must be
            tally.tried += 1
            tally.valid += 1
            continue
        tally.count(one_line and unchanged, status, f"VOC {document[:60]!r}")
    return tally


def random_json(rng: random.Random, depth: int = 0) -> Any:
    kind = rng.choice(
        ["null", "bool", "int", "float", "text", "list", "dict"][: 7 if depth < 3 else 5]
    )
    if kind == "null":
        return None
    if kind == "bool":
        return rng.random() < 0.5
    if kind == "int":
        return rng.choice([0, 1, -1, 2**63, -(2**70), rng.randint(-1000, 1000)])
    if kind == "float":
        return rng.choice([float("nan"), float("inf"), -float("inf"), 1e308, 0.5, -0.0])
    if kind == "text":
        return rng.choice(["yes", "true", "0", "hand", "\ud800", random_text(rng, 8)])
    if kind == "list":
        return [random_json(rng, depth + 1) for _ in range(rng.randint(0, 4))]
    return {random_text(rng, 4): random_json(rng, depth + 1) for _ in range(rng.randint(0, 4))}


def random_save_body(rng: random.Random) -> Any:
    box = {"x_min": 1, "y_min": 1, "x_max": 40, "y_max": 30, "class_name": "bowl"}
    box["source"] = "hand"
    body: dict[str, Any] = {"boxes": [box], "verified": False, "base_version": 0}
    kind = rng.choice(["body", "field", "box field", "extra", "missing"])
    if kind == "body":
        return random_json(rng)
    if kind == "field":
        body[rng.choice(sorted(body))] = random_json(rng)
    elif kind == "box field":
        box[rng.choice(sorted(box))] = random_json(rng)
    elif kind == "extra":
        body[random_text(rng, 5)] = random_json(rng)
    else:
        del body[rng.choice(sorted(body))]
    return body


def bench_save_bodies(client: Client, rng: random.Random, inputs: int) -> Tally:
    tally = Tally()
    for _ in range(inputs):
        body = random_save_body(rng)
        index = rng.randint(0, FRAMES - 1)
        _status, before = client.json("GET", "/api/recordings/ep.mcap/annotations", None)
        status, answer = client.json("PUT", f"/api/recordings/ep.mcap/frames/{index}", body)
        _status, after = client.json("GET", "/api/recordings/ep.mcap/annotations", None)
        if status == 200:  # a random change that still made a valid save
            tally.tried += 1
            tally.valid += 1
            continue
        one_line = isinstance(answer.get("detail"), str) and "\n" not in answer["detail"]
        unchanged = before["frames"] == after["frames"]
        tally.count(status in (409, 422) and one_line and unchanged, status, f"save {body!r:.80}")
    return tally


def bench_voc_folders(folder: Path) -> Tally:
    """`avil-label --import-voc` on folders with one unreadable or undecodable file beside a
    good one: exit 2 with one line per problem and nothing imported."""
    tally = Tally()
    makers: list[Callable[[Path], None]] = [
        lambda voc: (voc / "x.xml").mkdir(),
        lambda voc: (voc / "gone.xml").symlink_to(voc / "missing.xml"),
        lambda voc: (voc / "latin.xml").write_bytes(
            VALID_VOC.replace("bowl", "bôwl").encode("latin-1")
        ),
        lambda voc: (voc / "nan.xml").write_text(VALID_VOC.replace(">160<", ">nan<")),
        lambda voc: (voc / "utf32.xml").write_bytes(
            ('<?xml version="1.0" encoding="utf-32"?>' + VALID_VOC).encode("utf-8")
        ),
    ]
    for number in range(3 * len(makers)):
        with tempfile.TemporaryDirectory() as scratch:
            voc = Path(scratch)
            (voc / "ep_000002.xml").write_text(VALID_VOC.replace("ep_000001", "ep_000002"))
            makers[number % len(makers)](voc)
            errors = io.StringIO()
            with contextlib.redirect_stderr(errors), contextlib.redirect_stdout(io.StringIO()):
                try:
                    avil_label([str(folder), "--import-voc", str(voc), "--no-preannotate"])
                    code = 0
                except SystemExit as exit_info:
                    code = int(exit_info.code or 0)
                except Exception:  # a traceback: what this class must never give
                    code = 500
            lines = errors.getvalue().splitlines()
            refused = code == 2 and lines and "Traceback" not in errors.getvalue()
            tally.count(bool(refused), 500 if code == 500 else 400, f"VOC folder {number}")
    return tally


def bench_round_trip(folder: Path, rng: random.Random, inputs: int) -> Tally:
    """Recordings named with `_`, `__`, `%` and sub-folders, each labeled on one frame,
    exported as VOC and imported into an empty store: frames that come back on their own
    recording."""
    tally = Tally()
    names = ["my__ep.mcap", "my/ep.mcap", "50%/ep.mcap", "ep_000001.mcap", "a_/_b.mcap"]
    while len(names) < inputs:
        parts = ["".join(rng.choice("ab_%") for _ in range(rng.randint(1, 6))) for _ in range(2)]
        name = "/".join(parts[: rng.randint(1, 2)]) + ".mcap"
        if name not in names and not any(part in (".", "..") for part in name.split("/")):
            names.append(name)
    trip = folder / "trip"
    for name in names:
        (trip / name).parent.mkdir(parents=True, exist_ok=True)
        write_recording((trip / name).parent, Path(name).name.removesuffix(".mcap"))
    port = free_port()
    box = {"x_min": 1, "y_min": 1, "x_max": 40, "y_max": 30, "class_name": "bowl"}
    with served(LabelerConfig(trip, HOST, port, TOKEN)):
        trip_client = Client(port)
        for number, name in enumerate(names):
            labeled = {**box, "x_max": 10 + number, "source": "hand"}
            body = {"boxes": [labeled], "verified": False, "base_version": 0}
            status, _answer = trip_client.json(
                "PUT", f"/api/recordings/{quote(name)}/frames/2", body
            )
            if status != 200:
                raise RuntimeError(f"{name}: labeling for the round trip got {status}")
        _status, exported = trip_client.json("POST", "/api/export", {"format": "voc"})
    documents = [
        {"name": path.name, "xml": path.read_text()}
        for path in sorted(Path(exported["folder"]).glob("*.xml"))
    ]
    (trip / "avil_labels.sqlite").unlink()
    with served(LabelerConfig(trip, HOST, port, TOKEN)):
        trip_client = Client(port)
        status, answer = trip_client.json("POST", "/api/import/voc", {"documents": documents})
        for number, name in enumerate(names):
            path = f"/api/recordings/{quote(name)}/annotations"
            _status, saved = trip_client.json("GET", path, None)
            frame = saved["frames"].get("2")
            back = frame is not None and frame["boxes"][0]["x_max"] == 10 + number
            tally.count(back, status, f"round trip {name}: {answer}")
    return tally


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--inputs", type=int, default=200, help="inputs per random class")
    parser.add_argument("--seed", type=int, default=0)
    arguments = parser.parse_args()
    rng = random.Random(arguments.seed)
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        folder = root / "recordings"
        folder.mkdir()
        write_recording(folder, "ep")
        write_recording(root, "outside")
        client = Client(free_port())
        tallies: dict[str, Tally] = {}
        inputs = arguments.inputs
        with served(LabelerConfig(folder, HOST, client.port, TOKEN)):
            tallies["Host header not this server"] = bench_hosts(client, rng, inputs)
            tallies["Origin of another site or scheme"] = bench_origins(client, rng, inputs)
            tallies["token wrong, repeated, non-ASCII"] = bench_tokens(client, rng, inputs)
            for kind, tally in bench_folder_entries(client, folder).items():
                tallies[f"folder entry: {kind}"] = tally
            tallies["path segment of 256+ chars"] = bench_long_names(client, folder, rng, inputs)
            tallies["frame index outside"] = bench_frame_indices(client, rng, inputs)
            tallies["VOC document mutated"] = bench_voc_documents(client, rng, inputs)
            tallies["save body random"] = bench_save_bodies(client, rng, inputs)
        tallies["VOC folder, one bad file (CLI)"] = bench_voc_folders(folder)
        round_trip = bench_round_trip(root, rng, 40)
    print(f"{'class':<36} {'tried':>6} {'refused':>8} {'valid':>6} {'500s':>5} {'other':>6}")
    for name, tally in tallies.items():
        print(
            f"{name:<36} {tally.tried:>6} {tally.refused:>8} {tally.valid:>6} "
            f"{tally.server_errors:>5} {len(tally.other):>6}"
        )
        for described in tally.other[:3]:
            print(f"    other answer: {described}")
    print(
        f"VOC round trip of recording names: {round_trip.refused} of {round_trip.tried} "
        "frames back on their recording"
    )
    tried = sum(t.tried - t.valid for t in tallies.values())
    refused = sum(t.refused for t in tallies.values())
    errors = sum(t.server_errors for t in tallies.values())
    other = sum(len(t.other) for t in tallies.values())
    print(
        f"labeler reliability: {tried} bad inputs, {refused} refused as they must be, "
        f"{errors} answered 500, {other} answered otherwise"
    )


if __name__ == "__main__":
    main()
