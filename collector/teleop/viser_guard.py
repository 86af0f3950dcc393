"""`start_guarded_viser`: a `viser.ViserServer` whose every request first meets an
`AccessPolicy`.

viser serves its page and its WebSocket from one `websockets.asyncio.server.serve(...)`
call (in `viser/infra/_infra.py`), whose `process_request` hook answers the HTTP requests
and lets WebSocket upgrades through. viser takes no hook of its own, so while the
`ViserServer` starts, `websockets.asyncio.server.serve` is replaced by a function that wraps
the `process_request` of calls whose handler is viser's (other callers pass through
untouched). A refused request then gets its 400, 401 or 403 from the wrapper and never
reaches viser: no page, no upgrade, no scene message. If viser starts its server some other
way, the wrapper is never called and the start fails with an error instead of serving an
unguarded page.

viser also moves to the next port when the requested one is taken, and waits forever when
no port of the address can be bound; `start_guarded_viser` binds the address itself first
and checks the port viser bound, so both are one-line errors.
"""

from __future__ import annotations

import logging
import socket
import threading
from collections.abc import Awaitable, Callable, Iterator
from contextlib import contextmanager
from http import HTTPStatus

import viser
import viser.infra._infra
import websockets.asyncio.server
from websockets.asyncio.server import ServerConnection
from websockets.http11 import Request, Response

from collector.teleop.access import AccessPolicy, Refusal

ProcessRequest = Callable[[ServerConnection, Request], Awaitable[Response | None] | Response | None]

VISER_SERVER_MODULE = viser.infra._infra.__name__  # where viser's WebSocket handler lives
# Sent with every HTTP answer: no framing by other pages (clicks could be lured onto the
# page's buttons), no guessing of content types, no token in a Referer.
PAGE_HEADERS = {
    "X-Frame-Options": "DENY",
    "Content-Security-Policy": "frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
}
_serve_patch_lock = threading.Lock()
_log = logging.getLogger(__name__)


class RequestGuard:
    """Wraps viser's `process_request`; refuses every request (503) until `policy` is set,
    so nothing is served between the port opening and the policy knowing that port."""

    def __init__(self) -> None:
        self.policy: AccessPolicy | None = None
        self.viser_process_request: ProcessRequest | None = None  # what it wraps, once wrapped
        self.installed = False

    def wrap(self, inner: ProcessRequest | None) -> ProcessRequest:
        self.installed = True
        self.viser_process_request = inner

        def process_request(
            connection: ServerConnection, request: Request
        ) -> Awaitable[Response | None] | Response | None:
            return self._process(inner, connection, request)

        return process_request

    def _process(
        self, inner: ProcessRequest | None, connection: ServerConnection, request: Request
    ) -> Awaitable[Response | None] | Response | None:
        policy = self.policy
        if policy is None:
            return _refuse(connection, HTTPStatus.SERVICE_UNAVAILABLE, "the server is starting")
        refusal = policy.refusal(request.path, request.headers)
        if refusal is not None:
            _log_refusal(request, refusal)
            return _refuse(connection, refusal.status, refusal.reason)
        response = None if inner is None else inner(connection, request)
        cookie = policy.token_cookie(request.path)
        if isinstance(response, Awaitable):
            return _finish_later(response, cookie)
        return _finish(response, cookie)


def start_guarded_viser(host: str, port: int, guard: RequestGuard) -> viser.ViserServer:
    """A started `ViserServer` on `host:port` (0: any free port) behind `guard`.

    Raises OSError when the address cannot be bound or the port is taken, RuntimeError when
    this viser no longer starts its server where the guard hooks in."""
    check_bindable(host, port)
    with _serve_wrapped(guard):
        server = viser.ViserServer(host=host, port=port, verbose=False)
    try:
        if not guard.installed:
            raise RuntimeError(
                f"viser {viser.__version__} did not start its server through "
                "websockets.asyncio.server.serve: the teleop page's origin guard is not "
                "installed (see collector/teleop/viser_guard.py)"
            )
        if port != 0 and server.get_port() != port:  # taken since check_bindable
            raise OSError(f"cannot serve on {host} port {port}: address already in use")
    except BaseException:
        server.stop()
        raise
    return server


def check_bindable(host: str, port: int) -> None:
    """Bind `host:port` as the server will, then let it go: a taken port or an address this
    machine does not have is a one-line OSError here."""
    try:
        addresses = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as error:
        raise OSError(f"--host {host}: {error.strerror}") from None
    for family, kind, protocol, _, address in addresses:
        with socket.socket(family, kind, protocol) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as asyncio does
            if family == socket.AF_INET6:
                probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            try:
                probe.bind(address)
            except OSError as error:
                raise OSError(f"cannot serve on {host} port {port}: {error.strerror}") from None


@contextmanager
def _serve_wrapped(guard: RequestGuard) -> Iterator[None]:
    """Replace `websockets.asyncio.server.serve` while viser starts (the lock keeps two
    starts in one process from restoring each other's replacement)."""
    if viser.infra._infra.websockets.asyncio.server is not websockets.asyncio.server:
        raise RuntimeError(f"viser {viser.__version__} uses another websockets module")
    with _serve_patch_lock:
        original = websockets.asyncio.server.serve

        def serve(handler: object, *args: object, **kwargs: object) -> object:
            if getattr(handler, "__module__", None) == VISER_SERVER_MODULE:
                kwargs["process_request"] = guard.wrap(kwargs.get("process_request"))
            return original(handler, *args, **kwargs)

        websockets.asyncio.server.serve = serve
        try:
            yield
        finally:
            websockets.asyncio.server.serve = original


def _log_refusal(request: Request, refusal: Refusal) -> None:
    """A warning the operator sees: another site's page may be trying to drive the arm."""
    upgrade = [value.lower() for value in request.headers.get_all("Upgrade")]
    kind = "WebSocket" if "websocket" in upgrade else "HTTP"
    _log.warning(
        "refused %s request for %s (%d %s): Host %r, Origin %r",
        kind,
        request.path.partition("?")[0],  # without a query, which may hold a token
        refusal.status,
        refusal.reason,
        ", ".join(request.headers.get_all("Host")),
        ", ".join(request.headers.get_all("Origin")),
    )


def _refuse(connection: ServerConnection, status: HTTPStatus, reason: str) -> Response:
    return _finish(connection.respond(status, f"{reason}\n"), cookie=None)


def _finish(response: Response | None, cookie: str | None) -> Response | None:
    """`response` with the page headers (and the token cookie); None (an upgrade) as is."""
    if response is None:
        return None
    for name, value in PAGE_HEADERS.items():
        response.headers[name] = value
    if cookie is not None:
        response.headers["Set-Cookie"] = cookie
    return response


async def _finish_later(
    response: Awaitable[Response | None], cookie: str | None
) -> Response | None:
    return _finish(await response, cookie)
