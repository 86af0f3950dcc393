"""`SecurityMiddleware`: the rules a local web tool that serves files must keep.

- `Host` must be one of the bound names (DNS rebinding): 400 otherwise.
- With a token, every request carries it: header `X-Avil-Token`, cookie `avil_token`, or
  `?token=` (which sets the cookie); 401 otherwise.
- State-changing methods take only `application/json` bodies (no form or `text/plain`
  bodies, which browsers send cross-site without a preflight): 415 otherwise; and when the
  browser names an `Origin`, it must be this server: 403 otherwise.
- Request bodies are limited in size: 413 beyond it.
- Every response carries a Content-Security-Policy, `nosniff`, no referrer, no framing.
"""

from __future__ import annotations

import hmac
import json
from collections.abc import Iterable
from http.cookies import SimpleCookie
from urllib.parse import parse_qs, urlsplit

from starlette.types import ASGIApp, Message, Receive, Scope, Send

TOKEN_HEADER = "x-avil-token"
TOKEN_COOKIE = "avil_token"
CONTENT_SECURITY_POLICY = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob: data:; "
    "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
)
_STATE_CHANGING = frozenset({"POST", "PUT", "PATCH", "DELETE"})
_SECURITY_HEADERS = [
    (b"content-security-policy", CONTENT_SECURITY_POLICY.encode()),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-frame-options", b"DENY"),
    (b"cross-origin-resource-policy", b"same-origin"),
]


class SecurityMiddleware:
    def __init__(
        self,
        app: ASGIApp,
        *,
        allowed_hosts: Iterable[str],
        token: str | None,
        max_body_bytes: int,
    ) -> None:
        self.app = app
        self.allowed_hosts = frozenset(host.lower() for host in allowed_hosts)
        self.token = token
        self.max_body_bytes = max_body_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = {
            key.decode("latin-1"): value.decode("latin-1") for key, value in scope["headers"]
        }
        send = _with_security_headers(send)
        if headers.get("host", "").lower() not in self.allowed_hosts:
            await _refuse(send, 400, "Host header does not name this server")
            return
        query_token = parse_qs(scope.get("query_string", b"").decode("latin-1")).get("token")
        if self.token is not None:
            offered = [
                headers.get(TOKEN_HEADER),
                _cookie(headers.get("cookie", ""), TOKEN_COOKIE),
                *(query_token or []),
            ]
            if not any(o is not None and hmac.compare_digest(o, self.token) for o in offered):
                await _refuse(send, 401, "a valid token is required")
                return
            if query_token:
                send = _setting_token_cookie(send, self.token)
        if scope["method"] in _STATE_CHANGING:
            media_type = headers.get("content-type", "").split(";")[0].strip().lower()
            if media_type != "application/json":
                await _refuse(send, 415, "state-changing requests take application/json only")
                return
            origin = headers.get("origin")
            if origin is not None and urlsplit(origin).netloc.lower() not in self.allowed_hosts:
                await _refuse(send, 403, "cross-origin requests are refused")
                return
        declared = headers.get("content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.max_body_bytes):
            await _refuse(send, 413, f"request body over {self.max_body_bytes} bytes")
            return
        body = await self._read_body(receive)
        if body is None:
            await _refuse(send, 413, f"request body over {self.max_body_bytes} bytes")
            return
        await self.app(scope, _replay(body, receive), send)

    async def _read_body(self, receive: Receive) -> bytes | None:
        """The whole request body, or None once it passes the limit."""
        chunks: list[bytes] = []
        size = 0
        while True:
            message = await receive()
            if message["type"] != "http.request":
                return b"".join(chunks)
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_body_bytes:
                return None
            chunks.append(chunk)
            if not message.get("more_body", False):
                return b"".join(chunks)


def _cookie(header: str, name: str) -> str | None:
    cookie = SimpleCookie()
    cookie.load(header)
    morsel = cookie.get(name)
    return None if morsel is None else morsel.value


def _replay(body: bytes, receive: Receive) -> Receive:
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if not sent:
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return replay


def _with_security_headers(send: Send) -> Send:
    async def wrapped(message: Message) -> None:
        if message["type"] == "http.response.start":
            message = {**message, "headers": [*message.get("headers", []), *_SECURITY_HEADERS]}
        await send(message)

    return wrapped


def _setting_token_cookie(send: Send, token: str) -> Send:
    cookie = f"{TOKEN_COOKIE}={token}; HttpOnly; SameSite=Strict; Path=/".encode("latin-1")

    async def wrapped(message: Message) -> None:
        if message["type"] == "http.response.start":
            message = {**message, "headers": [*message.get("headers", []), (b"set-cookie", cookie)]}
        await send(message)

    return wrapped


async def _refuse(send: Send, status: int, detail: str) -> None:
    body = json.dumps({"detail": detail}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})
