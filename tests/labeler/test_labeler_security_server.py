"""The labeler's Host, Origin and token rules against the real app served by uvicorn on a
real port, with a real HTTP client (`http.client`: it sends headers byte for byte, repeated
headers included)."""

from __future__ import annotations

import fcntl
import http.client
import ipaddress
import json
import socket
import struct
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from labeler.config import LabelerConfig
from labeler.security import token_cookie_name
from tests.labeler_helpers import SERVER_START_TIMEOUT_S, free_port, save_body, uvicorn_server
from tests.recording_helpers import write_episode

TOKEN = "0123456789abcdef0123"
OTHER_TOKEN = "fedcba9876543210fedc"
SIOCGIFADDR = 0x8915  # Linux: the IPv4 address of an interface


@dataclass(frozen=True)
class Answer:
    status: int
    headers: list[tuple[str, str]]
    body: bytes


def send(
    address: str,
    port: int,
    path: str = "/api/classes",
    headers: list[tuple[str, str | bytes]] = (),
    method: str = "GET",
    body: bytes | None = None,
) -> Answer:
    """One request with exactly these headers (no Host unless given)."""
    connection = http.client.HTTPConnection(address, port, timeout=10)
    try:
        connection.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
        for name, value in headers:
            connection.putheader(name, value)
        if body is not None:
            connection.putheader("Content-Length", str(len(body)))
        connection.endheaders(body)
        response = connection.getresponse()
        return Answer(response.status, response.getheaders(), response.read())
    finally:
        connection.close()


def interface_ipv4_addresses() -> list[str]:
    """The machine's IPv4 interface addresses, asked of the kernel interface by interface
    (not the way the labeler finds them)."""
    addresses = []
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        for _index, name in socket.if_nameindex():
            request = struct.pack("256s", name.encode()[:15])
            try:
                answer = fcntl.ioctl(probe.fileno(), SIOCGIFADDR, request)
            except OSError:  # an interface without an IPv4 address
                continue
            addresses.append(socket.inet_ntoa(answer[20:24]))
    return addresses


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    write_episode(tmp_path, "ep", range(4))
    return tmp_path


@pytest.fixture
def token_server(folder: Path) -> Iterator[int]:
    """A loopback server that takes TOKEN; yields its port."""
    port = free_port()
    with uvicorn_server(LabelerConfig(folder, "127.0.0.1", port, TOKEN)):
        yield port


def test_bound_to_every_interface_the_machines_addresses_are_its_hosts(folder: Path) -> None:
    addresses = [a for a in interface_ipv4_addresses() if not ipaddress.ip_address(a).is_loopback]
    if not addresses:
        pytest.skip("this machine has no IPv4 address besides loopback")
    port = free_port()
    config = LabelerConfig(folder, "0.0.0.0", port, TOKEN, public_hosts=("lab.example",))
    token = [("X-Avil-Token", TOKEN)]
    with uvicorn_server(config):
        for address in [*addresses, "127.0.0.1"]:
            for host in (f"{address}:{port}", address):
                answer = send(address, port, headers=[("Host", host), *token])
                assert answer.status == 200, (host, answer.body)
        for host in (f"lab.example:{port}", f"LAB.example:{port}", f"0.0.0.0:{port}"):
            assert send(addresses[0], port, headers=[("Host", host), *token]).status == 200
        unknown = str(ipaddress.ip_address(addresses[0]) + 1)
        for host in (
            f"evil.example:{port}",
            f"lab.example.evil.example:{port}",
            f"{addresses[0]}:{port + 1}",
            f"{unknown}:{port}" if unknown not in addresses else "203.0.113.9",
            "",
        ):
            answer = send(addresses[0], port, headers=[("Host", host), *token])
            assert answer.status == 400, host
        twice = [("Host", f"{addresses[0]}:{port}"), ("Host", f"evil.example:{port}")]
        assert send(addresses[0], port, headers=[*twice, *token]).status == 400
        assert send(addresses[0], port, headers=token).status == 400  # no Host at all


def test_a_loopback_server_refuses_the_machines_other_addresses(folder: Path) -> None:
    port = free_port()
    with uvicorn_server(LabelerConfig(folder, "127.0.0.1", port)):
        assert send("127.0.0.1", port, headers=[("Host", f"localhost:{port}")]).status == 200
        for address in interface_ipv4_addresses():
            if not ipaddress.ip_address(address).is_loopback:
                answer = send("127.0.0.1", port, headers=[("Host", f"{address}:{port}")])
                assert answer.status == 400


def test_an_origin_of_another_scheme_is_refused(folder: Path) -> None:
    port = free_port()
    with uvicorn_server(LabelerConfig(folder, "127.0.0.1", port)):

        def save(origin: str, frame_index: int = 0) -> int:
            body = json.dumps(save_body([], 0)).encode()
            headers = [
                ("Host", f"127.0.0.1:{port}"),
                ("Content-Type", "application/json"),
                ("Origin", origin),
            ]
            path = f"/api/recordings/ep.mcap/frames/{frame_index}"
            return send("127.0.0.1", port, path, headers, "PUT", body).status

        for origin in (
            f"https://127.0.0.1:{port}",
            f"ws://127.0.0.1:{port}",
            f"127.0.0.1:{port}",
            f"http://127.0.0.1:{port}/",
            f"http://user@127.0.0.1:{port}",
            "null",
        ):
            assert save(origin) == 403, origin
        assert save(f"http://127.0.0.1:{port}", 0) == 200
        assert save(f"HTTP://localhost:{port}", 1) == 200


def test_one_token_in_one_place_lets_a_request_in(token_server: int) -> None:
    port = token_server
    host = [("Host", f"127.0.0.1:{port}")]
    cookie = token_cookie_name(port)
    assert send("127.0.0.1", port, headers=host).status == 401
    assert send("127.0.0.1", port, headers=[*host, ("X-Avil-Token", TOKEN)]).status == 200
    assert send("127.0.0.1", port, headers=[*host, ("Cookie", f"{cookie}={TOKEN}")]).status == 200
    by_query = send("127.0.0.1", port, f"/api/classes?token={TOKEN}", host)
    assert by_query.status == 200
    set_cookie = ("set-cookie", f"{cookie}={TOKEN}; HttpOnly; SameSite=Strict; Path=/")
    assert set_cookie in by_query.headers
    everywhere = [*host, ("X-Avil-Token", TOKEN), ("Cookie", f"other=1; {cookie}={TOKEN}")]
    assert send("127.0.0.1", port, f"/api/classes?token={TOKEN}", everywhere).status == 200


@pytest.mark.parametrize(
    ("query", "headers"),
    [
        (f"?token={OTHER_TOKEN}&token={TOKEN}", []),
        (f"?token={TOKEN}&token={OTHER_TOKEN}", []),
        (f"?token={TOKEN}&token={TOKEN}", []),
        (f"?token=&token={TOKEN}", []),
        (f"?token={OTHER_TOKEN}", [("X-Avil-Token", TOKEN)]),
        (f"?token={TOKEN}", [("X-Avil-Token", OTHER_TOKEN)]),
        ("", [("X-Avil-Token", TOKEN), ("X-Avil-Token", TOKEN)]),
        ("", [("X-Avil-Token", TOKEN), ("Cookie", "{cookie}=" + OTHER_TOKEN)]),
        (f"?token={TOKEN}", [("Cookie", "{cookie}=" + OTHER_TOKEN)]),
        ("", [("Cookie", f"{{cookie}}={TOKEN}; {{cookie}}={OTHER_TOKEN}")]),
        ("", [("Cookie", f"{{cookie}}={TOKEN}"), ("Cookie", f"{{cookie}}={OTHER_TOKEN}")]),
    ],
)
def test_two_tokens_in_one_request_are_refused(
    token_server: int, query: str, headers: list[tuple[str, str]]
) -> None:
    port = token_server
    cookie = token_cookie_name(port)
    headers = [(name, value.format(cookie=cookie)) for name, value in headers]
    answer = send(
        "127.0.0.1", port, f"/api/classes{query}", [("Host", f"127.0.0.1:{port}"), *headers]
    )
    assert answer.status == 401, answer.body
    assert json.loads(answer.body)["detail"].startswith(("a valid token", "the token is given"))
    set_cookies = [value for name, value in answer.headers if name.lower() == "set-cookie"]
    cleared = f"{cookie}=; Max-Age=0; HttpOnly; SameSite=Strict; Path=/"
    offered_cookie = any(name == "Cookie" for name, _value in headers)
    assert set_cookies == [cleared] * offered_cookie  # a stale cookie does not lock out


@pytest.mark.parametrize(
    ("path", "headers"),
    [
        ("/api/classes?token=%C3%A9", []),
        ("/api/classes?token=%FF%FE", []),
        (f"/api/classes?token={TOKEN[:-1]}%C3%A9", []),
        ("/api/classes", [("X-Avil-Token", b"\xe9")]),
        ("/api/classes", [("X-Avil-Token", TOKEN[:-1].encode() + b"\xe9")]),
        ("/api/classes", [("Cookie", b"avil_token_{port}=\xe9\xff")]),
    ],
)
def test_a_non_ascii_token_is_a_401(
    token_server: int, path: str, headers: list[tuple[str, bytes]]
) -> None:
    port = token_server
    headers = [(name, value.replace(b"{port}", str(port).encode())) for name, value in headers]
    answer = send("127.0.0.1", port, path, [("Host", f"127.0.0.1:{port}"), *headers])
    assert answer.status == 401, answer.body


def test_the_cli_prints_an_ipv6_address_in_brackets(folder: Path) -> None:
    port = free_port()
    command = [sys.executable, "-c", "from labeler.cli import main; main()"]
    process = subprocess.Popen(
        [*command, str(folder), "--host", "::1", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        first_line = process.stdout.readline()
    finally:
        process.terminate()
        process.wait(timeout=SERVER_START_TIMEOUT_S)
    assert first_line.strip() == f"avil labeler: http://[::1]:{port}/"
