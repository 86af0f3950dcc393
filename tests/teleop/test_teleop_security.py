"""The teleop page refuses requests from other sites, against the real viser server.

Real clients only: `websockets` for the WebSocket (it speaks viser's wire format here, so
an accepted connection is shown to stream the scene and press a button), `http.client` for
HTTP, and headless Chromium for a foreign page's script.
"""

from __future__ import annotations

import dataclasses
import http.client
import http.server
import socket
import threading
from collections.abc import Iterator
from pathlib import Path

import msgspec
import pytest
import viser
import zstandard
from playwright.sync_api import Page
from websockets.exceptions import InvalidStatus
from websockets.sync.client import ClientConnection, connect

from collector.sim.scene_config import SceneConfig
from collector.teleop import viser_guard
from collector.teleop.access import TOKEN_COOKIE, AccessPolicy, page_url
from collector.teleop.cli import main
from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import EpisodeState, SessionConfig
from collector.teleop.viser_guard import RequestGuard, check_bindable, start_guarded_viser
from tests.teleop_browser_helpers import chromium_page, open_teleop_page, wait_for

SCENE = SceneConfig(food_pieces=10)
TOKEN = "0123456789abcdef-teleop"
SUBPROTOCOL = f"viser-v{viser.__version__}"  # what viser's page asks for


def teleop_server(folder: Path, token: str | None = None) -> TeleopServer:
    config = TeleopServerConfig(
        session=SessionConfig(folder=folder), scene=SCENE, port=0, token=token
    )
    server = TeleopServer(config)
    server.start()
    return server


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TeleopServer]:
    """One server for the tests that only knock: each checks it is left untouched."""
    teleop = teleop_server(tmp_path_factory.mktemp("recordings"))
    yield teleop
    teleop.close()


@pytest.fixture(scope="module")
def token_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TeleopServer]:
    teleop = teleop_server(tmp_path_factory.mktemp("recordings"), TOKEN)
    yield teleop
    teleop.close()


@pytest.fixture
def own_server(tmp_path: Path) -> Iterator[TeleopServer]:
    """A server for one test that drives its session or changes its policy."""
    teleop = teleop_server(tmp_path)
    yield teleop
    teleop.close()


@pytest.fixture
def own_token_server(tmp_path: Path) -> Iterator[TeleopServer]:
    teleop = teleop_server(tmp_path, TOKEN)
    yield teleop
    teleop.close()


def port_of(server: TeleopServer) -> int:
    return server.server.get_port()


def open_socket(
    server: TeleopServer,
    *,
    origin: str | None = None,
    host: str | None = None,
    path: str = "/",
    headers: dict[str, str] | None = None,
) -> ClientConnection:
    """A WebSocket to the server's loopback port, naming `host` (default: the real one)."""
    port = port_of(server)
    sock = socket.create_connection(("127.0.0.1", port), timeout=10)
    return connect(
        f"ws://{host or f'127.0.0.1:{port}'}{path}",
        sock=sock,
        origin=origin,  # type: ignore[arg-type]
        subprotocols=[SUBPROTOCOL],  # type: ignore[list-item]
        additional_headers=headers,
        open_timeout=10,
        max_size=None,  # the first frame carries the whole scene (meshes and all)
    )


def refused_status(server: TeleopServer, **options: object) -> int:
    """The HTTP status that refuses the upgrade (fails if the WebSocket opens)."""
    with pytest.raises(InvalidStatus) as refused:
        open_socket(server, **options).close()  # type: ignore[arg-type]
    response = refused.value.response
    assert b"<html" not in response.body  # a one-line reason, not the page
    return response.status_code


def http_get(
    server: TeleopServer, path: str = "/", headers: dict[str, str] | None = None
) -> http.client.HTTPResponse:
    port = port_of(server)
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    connection.request("GET", path, headers={"Host": f"127.0.0.1:{port}", **(headers or {})})
    response = connection.getresponse()
    response.read()
    connection.close()
    return response


def viser_messages(frame: bytes) -> list[dict]:
    """The messages of one viser frame: sizes, zstd-compressed msgpack, binary buffers."""
    size = int.from_bytes(frame[:8], "little")
    compressed_size = int.from_bytes(frame[8:16], "little")
    packed = zstandard.ZstdDecompressor().decompress(
        frame[16 : 16 + compressed_size], max_output_size=size
    )
    return msgspec.msgpack.decode(packed)["messages"]


def button_uuid(connection: ClientConnection, label_start: str) -> str:
    """Read the streamed scene until the button whose label starts so arrives."""
    for _ in range(200):
        for message in viser_messages(connection.recv(timeout=10)):
            label = message.get("props", {}).get("label") or ""
            if message["type"] == "GuiButtonMessage" and label.startswith(label_start):
                return message["uuid"]
    raise AssertionError(f"no {label_start!r} button in the first 200 frames")


def announce_camera(connection: ClientConnection) -> None:
    """What the page sends first: viser counts a client as connected from its camera on."""
    camera = {
        "type": "ViewerCameraMessage",
        "wxyz": (1.0, 0.0, 0.0, 0.0),
        "position": (0.5, 1.0, 0.6),
        "fov": 1.0,
        "near": 0.01,
        "far": 100.0,
        "image_height": 480,
        "image_width": 640,
        "look_at": (0.0, 0.4, 0.2),
        "up_direction": (0.0, 0.0, 1.0),
    }
    connection.send(msgspec.msgpack.encode(camera))


def press(connection: ClientConnection, uuid: str) -> None:
    """What the page sends when its button is clicked."""
    update = {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": True}}
    connection.send(msgspec.msgpack.encode(update))


def assert_untouched(server: TeleopServer) -> None:
    assert server.server.get_clients() == {}
    assert server.session.state is EpisodeState.IDLE
    assert list(server.config.session.folder.iterdir()) == []


@pytest.mark.parametrize(
    "origin",
    [
        "http://evil.example",
        "null",
        "https://127.0.0.1:{port}",  # the right host under another scheme
        "http://127.0.0.1:{other_port}",  # another page served on this machine
        "http://127.0.0.1",
        "http://127.0.0.1:{port}.evil.example",
        "http://evil.example:{port}",
    ],
)
def test_foreign_origins_are_refused_before_any_scene_message(
    server: TeleopServer, origin: str
) -> None:
    port = port_of(server)
    assert refused_status(server, origin=origin.format(port=port, other_port=port + 1)) == 403
    assert_untouched(server)


@pytest.mark.parametrize(
    "host", ["evil.example", "evil.example:{port}", "127.0.0.1:{other_port}", "127.0.0.1"]
)
def test_a_foreign_host_is_refused_on_the_upgrade(server: TeleopServer, host: str) -> None:
    port = port_of(server)
    named = host.format(port=port, other_port=port + 1)
    assert refused_status(server, host=named, origin=f"http://{named}") == 400
    assert refused_status(server, host=named) == 400
    assert_untouched(server)


@pytest.mark.parametrize("name", ["127.0.0.1", "localhost"])
def test_the_pages_own_origin_streams_and_drives_the_session(
    own_server: TeleopServer, name: str
) -> None:
    server = own_server
    origin = f"http://{name}:{port_of(server)}"
    with open_socket(server, origin=origin, host=origin.removeprefix("http://")) as connection:
        start = button_uuid(connection, "Start recording")
        announce_camera(connection)
        press(connection, start)
        wait_for(lambda: server.session.state is EpisodeState.RECORDING, "recording to start")
        press(connection, start)
        wait_for(lambda: server.session.state is EpisodeState.REVIEW, "recording to stop")


def test_http_answers_only_its_own_host_and_origin(server: TeleopServer) -> None:
    port = port_of(server)
    page = http_get(server)
    assert page.status == 200 and page.getheader("Content-Type", "").startswith("text/html")
    assert page.getheader("X-Frame-Options") == "DENY"  # no framing by another page
    assert page.getheader("Content-Security-Policy") == "frame-ancestors 'none'"
    assert http_get(server, headers={"Host": "evil.example"}).status == 400
    assert http_get(server, headers={"Host": f"evil.example:{port}"}).status == 400
    assert http_get(server, headers={"Origin": "http://evil.example"}).status == 403
    assert http_get(server, headers={"Origin": f"http://127.0.0.1:{port}"}).status == 200


def test_the_token_is_required_and_travels_in_a_cookie(token_server: TeleopServer) -> None:
    port = port_of(token_server)
    assert http_get(token_server).status == 401
    assert http_get(token_server, "/?token=wrong-wrong-wrong").status == 401
    opened = http_get(token_server, f"/?token={TOKEN}")
    assert opened.status == 200
    cookie = opened.getheader("Set-Cookie", "")
    assert cookie.startswith(f"{TOKEN_COOKIE}={TOKEN};") and "SameSite=Strict" in cookie
    # The page's WebSocket URL has no query: the cookie carries the token there.
    origin = f"http://127.0.0.1:{port}"
    assert refused_status(token_server, origin=origin) == 401
    with open_socket(
        token_server, origin=origin, headers={"Cookie": f"{TOKEN_COOKIE}={TOKEN}"}
    ) as connection:
        assert button_uuid(connection, "Start recording")
    # Its own origin does not stand in for the token, nor the token for the origin.
    assert (
        refused_status(token_server, origin="http://evil.example", path=f"/?token={TOKEN}") == 403
    )


@pytest.mark.parametrize(
    ("path", "headers", "status"),
    [
        (f"/?token=wrong&token={TOKEN}", {}, 400),
        (f"/?token={TOKEN}&token={TOKEN}", {}, 400),
        ("/?token=%C3%A9", {}, 401),
        ("/?token=%E9", {}, 401),
        ("/", {"X-Avil-Token": "\xe9"}, 401),  # http.client sends it as the byte 0xe9
        (f"/?token={TOKEN}", {"X-Avil-Token": "wrong"}, 401),
        ("/", {"Cookie": f"{TOKEN_COOKIE}=wrong"}, 401),
        ("/", {"Cookie": "\xe9=\xe9; ;;="}, 401),
        (f"/?token={TOKEN}", {"Cookie": f"{TOKEN_COOKIE}=left-by-an-earlier-run"}, 200),
        ("/", {"X-Avil-Token": TOKEN}, 200),
    ],
)
def test_odd_tokens_are_refused_as_4xx(
    token_server: TeleopServer, path: str, headers: dict[str, str], status: int
) -> None:
    assert http_get(token_server, path, headers).status == status


def test_the_guard_sits_where_the_installed_viser_serves_its_page(server: TeleopServer) -> None:
    """Fails when a viser upgrade stops serving through the hooked `process_request`."""
    assert server.guard.installed
    inner = server.guard.viser_process_request
    assert inner is not None and inner.__module__ == viser_guard.VISER_SERVER_MODULE
    assert inner.__qualname__.endswith("viser_http_server")


def test_a_viser_that_starts_elsewhere_fails_to_start(monkeypatch: pytest.MonkeyPatch) -> None:
    """If the hook is not reached, no server is left serving an unguarded page."""
    monkeypatch.setattr(viser_guard, "VISER_SERVER_MODULE", "viser.somewhere_else")
    port = free_port()
    with pytest.raises(RuntimeError, match="origin guard is not installed"):
        start_guarded_viser("127.0.0.1", port, RequestGuard())
    check_bindable("127.0.0.1", port)  # nothing listens there any more


def test_nothing_is_served_before_the_policy_is_set() -> None:
    guard = RequestGuard()
    viser_server = start_guarded_viser("127.0.0.1", 0, guard)
    try:
        port = viser_server.get_port()
        connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        connection.request("GET", "/", headers={"Host": f"127.0.0.1:{port}"})
        assert connection.getresponse().status == 503
        guard.policy = AccessPolicy.for_server("127.0.0.1", port)
        connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        connection.request("GET", "/", headers={"Host": f"127.0.0.1:{port}"})
        assert connection.getresponse().status == 200
    finally:
        viser_server.stop()


def test_a_taken_port_is_a_one_line_error(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    with socket.create_server(("127.0.0.1", 0)) as taken:
        port = taken.getsockname()[1]
        assert main([str(tmp_path), "--port", str(port)]) == 2
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0 and f"port {port}: address already in use" in error.lower()


@pytest.mark.parametrize(
    ("options", "complaint"),
    [
        (["--host", "0.0.0.0"], "--allow-remote"),
        (["--host", "192.0.2.7", "--allow-remote"], "--token"),
        (["--host", "0.0.0.0", "--allow-remote", "--token", "short"], "at least 16"),
        (["--token", "sixteen chars but spaces"], "--token"),
        (["--host", "no.such.host.invalid", "--allow-remote", "--token", TOKEN], "--host"),
    ],
)
def test_unsafe_or_bad_hosts_and_tokens_are_one_line_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture, options: list[str], complaint: str
) -> None:
    assert main([str(tmp_path), "--port", str(free_port()), *options]) == 2
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0 and complaint in error


def test_page_urls_bracket_ipv6_and_carry_the_token() -> None:
    assert page_url("::1", 8080) == "http://[::1]:8080/"
    assert page_url("127.0.0.1", 8080, token=TOKEN) == f"http://127.0.0.1:8080/?token={TOKEN}"
    assert page_url("0.0.0.0", 8080, ["robot.lan"]) == "http://robot.lan:8080/"
    policy = AccessPolicy.for_server("0.0.0.0", 8080, ["Robot.LAN"])
    assert {"robot.lan:8080", "[::1]:8080", "localhost:8080"} <= policy.hosts
    assert f"{socket.gethostname().lower()}:8080" in policy.hosts
    assert "0.0.0.0:8080" not in policy.hosts


def test_an_ipv6_loopback_server_prints_and_answers_its_bracketed_url(tmp_path: Path) -> None:
    try:
        check_bindable("::1", 0)
    except OSError:
        pytest.fail("this machine has no IPv6 loopback (::1)")
    config = TeleopServerConfig(
        session=SessionConfig(folder=tmp_path), scene=SCENE, host="::1", port=0
    )
    server = TeleopServer(config)
    try:
        port = port_of(server)
        assert server.url == f"http://[::1]:{port}/"
        connection = http.client.HTTPConnection("::1", port, timeout=10)
        connection.request("GET", "/", headers={"Origin": f"http://[::1]:{port}"})
        assert connection.getresponse().status == 200
    finally:
        server.close()


# In a real browser -----------------------------------------------------------------------

OPEN_SOCKET_JS = """([url, protocol]) => new Promise(resolve => {
    const socket = new WebSocket(url, [protocol]);
    socket.onopen = () => { resolve("open"); socket.close(); };
    socket.onerror = () => resolve("error");
})"""


def socket_from_page(page: Page, url: str) -> str:
    """ "open" or "error": what a WebSocket the page's own script opens to `url` meets."""
    return page.evaluate(OPEN_SOCKET_JS, [url, SUBPROTOCOL])


class ForeignSite:
    """Another page on this machine (another loopback port): a one-line HTML page."""

    def __init__(self) -> None:
        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                body = b"<!doctype html><title>another site</title>"
                self.send_response(200)
                self.send_header("Content-Type", "text/html")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *args: object) -> None:
                pass

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.origin = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        self.url = f"{self.origin}/"
        self._thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def foreign_site() -> Iterator[ForeignSite]:
    site = ForeignSite()
    yield site
    site.close()


@pytest.fixture
def page() -> Iterator[Page]:
    with chromium_page({"width": 800, "height": 600}) as browser_page:
        yield browser_page


def refusals(caplog: pytest.LogCaptureFixture) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == viser_guard.__name__]


@pytest.mark.browser
def test_a_page_of_another_site_cannot_open_the_socket(
    own_server: TeleopServer,
    foreign_site: ForeignSite,
    page: Page,
    caplog: pytest.LogCaptureFixture,
) -> None:
    server = own_server
    socket_url = f"ws://127.0.0.1:{port_of(server)}"
    page.goto(foreign_site.url)
    assert socket_from_page(page, socket_url) == "error"
    [refusal] = refusals(caplog)  # the guard refused it, not the browser
    assert refusal.startswith("refused WebSocket request for / (403 ")
    assert f"Origin '{foreign_site.origin}'" in refusal
    assert_untouched(server)
    # The same page opens the socket once the policy takes its origin: nothing else stops it.
    policy = server.guard.policy
    assert policy is not None
    server.guard.policy = dataclasses.replace(
        policy, hosts=policy.hosts | {foreign_site.origin.removeprefix("http://")}
    )
    assert socket_from_page(page, socket_url) == "open"


@pytest.mark.browser
def test_the_page_works_with_a_token_and_only_with_it(
    own_token_server: TeleopServer,
    foreign_site: ForeignSite,
    page: Page,
    caplog: pytest.LogCaptureFixture,
) -> None:
    token_server = own_token_server
    port = port_of(token_server)
    socket_url = f"ws://127.0.0.1:{port}"
    page.goto(f"http://127.0.0.1:{port}/")  # without the token: a 401 of the page's origin
    assert socket_from_page(page, socket_url) == "error"
    refused = refusals(caplog)  # the page (and the browser's favicon request), the socket
    assert all(" (401 " in message for message in refused)
    assert any(message.startswith("refused WebSocket request for / (401 ") for message in refused)
    open_teleop_page(page, token_server)  # the printed URL, with ?token=: sets the cookie
    page.keyboard.press("r")
    wait_for(lambda: token_server.session.state is EpisodeState.RECORDING, "recording to start")
    # The cookie goes with a foreign page's socket too (same site, other port): the origin
    # check keeps it out.
    caplog.clear()
    page.goto(foreign_site.url)
    assert socket_from_page(page, socket_url) == "error"
    [refusal] = refusals(caplog)
    assert refusal.startswith("refused WebSocket request for / (403 ")


def free_port() -> int:
    with socket.create_server(("127.0.0.1", 0)) as probe:
        return probe.getsockname()[1]
