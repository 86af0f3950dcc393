"""`SecurityMiddleware`: the rules a local web tool that serves files must keep.

- `Host` must be given once and name this server (DNS rebinding): 400 otherwise.
- With a token, every request carries it: header `X-Avil-Token`, cookie
  `avil_token_<port>` (one per server, since cookies do not tell ports apart), or `?token=`
  (which sets the cookie); 401 otherwise. A request that offers a token twice in one place,
  or two different tokens in any mix of places, is refused: 401 (and the cookie is cleared,
  so a stale one does not lock the page out). Tokens are compared as bytes in constant time.
- State-changing methods take only `application/json` bodies (no form or `text/plain`
  bodies, which browsers send cross-site without a preflight): 415 otherwise; and when the
  browser names an `Origin`, it must be this server, scheme included: 403 otherwise.
- Request bodies are limited in size: 413 beyond it.
- Every response carries a Content-Security-Policy, `nosniff`, no referrer, no framing.
"""

from __future__ import annotations

import hmac
import json
from collections.abc import Iterable
from dataclasses import dataclass
from urllib.parse import parse_qsl

from starlette.types import ASGIApp, Message, Receive, Scope, Send

TOKEN_HEADER = b"x-avil-token"
TOKEN_QUERY = "token"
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


def token_cookie_name(port: int) -> str:
    """The cookie that carries the token of the server on `port`."""
    return f"avil_token_{port}"


class SecurityMiddleware:
    def __init__(
        self,
        app: ASGIApp,
        *,
        allowed_hosts: Iterable[str],
        token: str | None,
        token_cookie: str,
        max_body_bytes: int,
    ) -> None:
        self.app = app
        self.allowed_hosts = frozenset(host.lower() for host in allowed_hosts)
        self.allowed_host_headers = frozenset(host.encode() for host in self.allowed_hosts)
        self.token = None if token is None else token.encode("ascii")
        self.token_cookie = token_cookie
        self.max_body_bytes = max_body_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = {
            key.decode("latin-1"): value.decode("latin-1") for key, value in scope["headers"]
        }
        send = _with_security_headers(send)
        host_headers = [value for key, value in scope["headers"] if key == b"host"]
        if len(host_headers) != 1 or host_headers[0].lower() not in self.allowed_host_headers:
            await _refuse(send, 400, "Host header does not name this server")
            return
        if self.token is not None:
            offered = _offered_tokens(scope, self.token_cookie)
            refusal = _token_refusal(offered, self.token)
            if refusal is not None:
                if offered.cookie:
                    send = _setting_cookie(send, f"{self.token_cookie}=; Max-Age=0")
                await _refuse(send, 401, refusal)
                return
            if offered.query:
                send = _setting_cookie(send, f"{self.token_cookie}={self.token.decode()}")
        if scope["method"] in _STATE_CHANGING:
            media_type = headers.get("content-type", "").split(";")[0].strip().lower()
            if media_type != "application/json":
                await _refuse(send, 415, "state-changing requests take application/json only")
                return
            origin = headers.get("origin")
            if origin is not None and not self._is_own_origin(origin, scope["scheme"]):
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

    def _is_own_origin(self, origin: str, scheme: str) -> bool:
        """Whether `origin` is `<this server's scheme>://<an allowed host>`, nothing more."""
        given_scheme, separator, host = origin.lower().partition("://")
        return separator == "://" and given_scheme == scheme and host in self.allowed_hosts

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


@dataclass(frozen=True)
class _OfferedTokens:
    """Every token a request carries, as bytes, by where it carries it."""

    header: list[bytes]
    cookie: list[bytes]
    query: list[bytes]


def _token_refusal(offered: _OfferedTokens, token: bytes) -> str | None:
    """Why the offered tokens do not let the request in, or None when they do."""
    every = [*offered.header, *offered.cookie, *offered.query]
    if not every:
        return "a valid token is required"
    if max(len(offered.header), len(offered.cookie), len(offered.query)) > 1:
        return "the token is given more than once in one place"
    if not all(hmac.compare_digest(value, token) for value in every):
        return "a valid token is required (every token the request carries must be it)"
    return None


def _offered_tokens(scope: Scope, cookie_name: str) -> _OfferedTokens:
    header = [value for key, value in scope["headers"] if key == TOKEN_HEADER]
    cookie = [
        value
        for key, cookie_header in scope["headers"]
        if key == b"cookie"
        for name, value in _cookie_pairs(cookie_header)
        if name == cookie_name.encode()
    ]
    query_string = scope.get("query_string", b"").decode("latin-1")
    query = [
        value.encode("latin-1")
        for name, value in parse_qsl(query_string, keep_blank_values=True, encoding="latin-1")
        if name == TOKEN_QUERY
    ]
    return _OfferedTokens(header, cookie, query)


def _cookie_pairs(cookie_header: bytes) -> list[tuple[bytes, bytes]]:
    """The `name=value` pairs of a `Cookie` header, as its bytes."""
    pairs = []
    for part in cookie_header.split(b";"):
        name, separator, value = part.strip().partition(b"=")
        if separator:
            pairs.append((name.strip(), value.strip()))
    return pairs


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


def _setting_cookie(send: Send, cookie: str) -> Send:
    header = f"{cookie}; HttpOnly; SameSite=Strict; Path=/".encode("ascii")

    async def wrapped(message: Message) -> None:
        if message["type"] == "http.response.start":
            message = {**message, "headers": [*message.get("headers", []), (b"set-cookie", header)]}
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
