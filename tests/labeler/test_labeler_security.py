"""The labeler's security rules, each against the real app."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from labeler.cli import main
from labeler.security import CONTENT_SECURITY_POLICY
from tests.labeler_helpers import box, labeler_client, save_body
from tests.recording_helpers import write_episode

EP = "/api/recordings/ep.mcap"


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    recordings = tmp_path / "recordings"
    recordings.mkdir()
    write_episode(recordings, "ep", range(6))
    write_episode(tmp_path, "secret", range(3))  # beside the folder, never to be served
    return recordings


@pytest.mark.parametrize(
    "name",
    [
        "../secret.mcap",
        "..%2Fsecret.mcap",
        "..%2fsecret.mcap",
        "%2e%2e/secret.mcap",
        "%2E%2E%2Fsecret.mcap",
        "..%252Fsecret.mcap",
        "sub/../../secret.mcap",
        "%2Fetc%2Fpasswd.mcap",
        "..\\secret.mcap",
        "..%5Csecret.mcap",
        "ep.mcap%00.jpg",
        "link_out.mcap",
        "dir_link/secret.mcap",
    ],
)
def test_recording_names_that_leave_the_folder_are_refused(folder: Path, name: str) -> None:
    (folder / "link_out.mcap").symlink_to(folder.parent / "secret.mcap")
    (folder / "dir_link").symlink_to(folder.parent, target_is_directory=True)
    with labeler_client(folder) as client:
        for path in ("frames/0.jpg", "annotations", "frames/0/mask.png"):
            response = client.get(f"/api/recordings/{name}/{path}")
            assert response.status_code in (404, 422), (name, path)
            assert response.headers["content-type"] == "application/json"
        put = client.put(f"/api/recordings/{name}/frames/0", json=save_body([], 0))
        assert put.status_code in (404, 422)
        assert client.post("/api/recover", json={"name": name}).status_code == 404
    listed = [p.name for p in folder.iterdir()]
    assert "secret.mcap" not in listed


def test_a_link_inside_the_folder_to_a_file_inside_is_served(folder: Path) -> None:
    os.symlink(folder / "ep.mcap", folder / "alias.mcap")
    with labeler_client(folder) as client:
        assert client.get("/api/recordings/alias.mcap/frames/0.jpg").status_code == 200
        saved = client.put(
            "/api/recordings/alias.mcap/frames/1", json=save_body([box(1, 1, 9, 9)], 0)
        )
        assert saved.status_code == 200
        assert (
            "1" in client.get(f"{EP}/annotations").json()["frames"]
        )  # one file, one set of labels


@pytest.mark.parametrize(
    "host", ["evil.example", "evil.example:8765", "127.0.0.1:9999", "127.0.0.1.nip.io:8765", ""]
)
def test_requests_naming_another_host_are_refused(folder: Path, host: str) -> None:
    with labeler_client(folder) as client:
        assert client.get("/", headers={"Host": host}).status_code == 400
        assert client.get(f"{EP}/frames/0.jpg", headers={"Host": host}).status_code == 400
        refused = client.put(f"{EP}/frames/0", json=save_body([], 0), headers={"Host": host})
        assert refused.status_code == 400
        assert client.get(f"{EP}/annotations").json()["frames"] == {}
        for allowed in ("127.0.0.1:8765", "localhost:8765", "127.0.0.1"):
            assert client.get("/", headers={"Host": allowed}).status_code == 200


@pytest.mark.parametrize(
    ("content_type", "body"),
    [
        ("application/x-www-form-urlencoded", "boxes=&verified=true&base_version=0"),
        (
            "multipart/form-data; boundary=x",
            '--x\r\nContent-Disposition: form-data; name="a"\r\n\r\n1\r\n--x--',
        ),
        ("text/plain", '{"boxes": [], "verified": true, "base_version": 0}'),
        ("text/plain;charset=UTF-8", '{"boxes": [], "verified": true, "base_version": 0}'),
        (None, '{"boxes": [], "verified": true, "base_version": 0}'),
    ],
)
def test_state_changing_requests_take_only_json(
    folder: Path, content_type: str | None, body: str
) -> None:
    headers = {} if content_type is None else {"Content-Type": content_type}
    with labeler_client(folder) as client:
        for method, path in [
            ("PUT", f"{EP}/frames/0"),
            ("POST", f"{EP}/verify"),
            ("POST", f"{EP}/fill"),
            ("POST", f"{EP}/preannotate"),
            ("PUT", "/api/classes"),
            ("POST", "/api/export"),
            ("POST", "/api/import/voc"),
            ("POST", "/api/recover"),
        ]:
            response = client.request(method, path, content=body, headers=headers)
            assert response.status_code == 415, (method, path)
        assert client.get(f"{EP}/annotations").json()["frames"] == {}
        assert not (folder / "exports").exists()


@pytest.mark.parametrize("origin", ["http://evil.example", "null", "http://127.0.0.1:9999"])
def test_state_changing_requests_from_another_origin_are_refused(folder: Path, origin: str) -> None:
    with labeler_client(folder) as client:
        refused = client.put(f"{EP}/frames/0", json=save_body([], 0), headers={"Origin": origin})
        assert refused.status_code == 403
        assert client.get(f"{EP}/annotations").json()["frames"] == {}
        same = client.put(
            f"{EP}/frames/0", json=save_body([], 0), headers={"Origin": "http://127.0.0.1:8765"}
        )
        assert same.status_code == 200


def test_request_bodies_over_the_limit_are_refused(folder: Path) -> None:
    with labeler_client(folder, max_body_bytes=2_000) as client:
        labels = [box(1, 1, 5, 5)] * 40
        too_big = client.put(f"{EP}/frames/0", json=save_body(labels, 0))
        assert too_big.status_code == 413
        chunked = client.put(
            f"{EP}/frames/0",
            content=(part for part in [b'{"boxes": [', b" " * 3_000, b'], "verified": false}']),
            headers={"Content-Type": "application/json"},
        )
        assert chunked.status_code == 413
        assert client.put(f"{EP}/frames/0", json=save_body(labels[:5], 0)).status_code == 200


def test_script_in_a_label_is_stored_as_text_and_never_served_as_html(folder: Path) -> None:
    script = '<script>alert("x")</script><img src=x onerror=alert(1)>'
    with labeler_client(folder) as client:
        assert client.put("/api/classes", json={"classes": ["bowl", script]}).status_code == 200
        saved = client.put(
            f"{EP}/frames/0", json=save_body([box(1, 1, 9, 9, class_name=script)], 0)
        )
        assert saved.status_code == 200
        annotations = client.get(f"{EP}/annotations")
        assert annotations.headers["content-type"] == "application/json"
        assert annotations.json()["frames"]["0"]["boxes"][0]["class_name"] == script
        page = client.get("/")
        assert script not in page.text
        for response in (page, annotations, client.get(f"{EP}/frames/0.jpg")):
            assert response.headers["x-content-type-options"] == "nosniff"
            assert response.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
        assert "script-src 'self'" in CONTENT_SECURITY_POLICY
        assert "unsafe-inline" not in CONTENT_SECURITY_POLICY


def test_a_token_is_required_from_every_request_when_set(folder: Path) -> None:
    token = "t" * 24
    with labeler_client(folder, token=token) as client:
        assert client.get("/").status_code == 401
        assert client.get(f"{EP}/frames/0.jpg").status_code == 401
        assert client.get("/", headers={"X-Avil-Token": "wrong" * 5}).status_code == 401
        assert client.get(f"{EP}/frames/0.jpg", headers={"X-Avil-Token": token}).status_code == 200
        page = client.get(f"/?token={token}")
        assert page.status_code == 200
        assert (
            "HttpOnly" in page.headers["set-cookie"]
            and "SameSite=Strict" in page.headers["set-cookie"]
        )
        assert client.get(f"{EP}/annotations").status_code == 200  # the cookie now


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--host", "0.0.0.0"], "needs --allow-remote"),
        (["--host", "0.0.0.0", "--allow-remote"], "needs --token"),
        (["--host", "0.0.0.0", "--allow-remote", "--token", "short"], "needs --token"),
        (["--host", "192.168.1.5", "--token", "x" * 20], "needs --allow-remote"),
        (["--host", "0.0.0.0", "--allow-remote", "--token", "é" * 20], "--token: the token"),
        (["--token", "x" * 10 + "; Path=/"], "--token: the token takes"),
        (["--public-host", "lab.example:80"], "is not a host name"),
        (["--public-host", "lab_example"], "is not a host name"),
    ],
)
def test_binding_off_loopback_takes_a_flag_and_a_token(
    folder: Path, arguments: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([str(folder), *arguments])
    assert exit_info.value.code == 2
    error = capsys.readouterr().err
    assert message in error and "Traceback" not in error and len(error.splitlines()) == 1


def test_a_missing_folder_is_a_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path / "missing")])
    assert exit_info.value.code == 2
    assert "missing: not a folder" in capsys.readouterr().err
