"""`AccessPolicy`: which HTTP requests and WebSocket upgrades the teleop page answers.

The page drives the arm and writes recordings, and a browser lets every web page it has
open send requests to a loopback server. So each request, the page's own files and the
WebSocket upgrade alike, must:

- name this server in exactly one `Host` header: a loopback name, the bound address or a
  public name, with the bound port. Any other name is DNS rebinding: 400.
- when it carries `Origin` (browsers send one on every WebSocket upgrade), carry this
  server's own origin, `http://<an allowed Host>`. Another page's origin, `null`, or the
  right host under another scheme is cross-site WebSocket hijacking: 403.
- with a token, carry it (401 otherwise): in `?token=` (once: a repeated parameter is a 400),
  in the header `X-Avil-Token`, or in the cookie `avil_teleop_token` that a valid `?token=`
  sets. Tokens compare as bytes in constant time, so a non-ASCII one is a plain mismatch. The
  cookie counts only when the request offers no other token: a cookie left by an earlier
  run with another token does not lock out the URL this run printed.

The labeler keeps the same rules for its ASGI app in `labeler.security`; the two packages
stay independent (neither imports the other), as the rules meet different servers.
"""

from __future__ import annotations

import hmac
import ipaddress
import re
import socket
from collections.abc import Iterable
from dataclasses import dataclass
from http import HTTPStatus
from http.cookies import CookieError, SimpleCookie
from typing import Protocol
from urllib.parse import parse_qs, quote

LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
WILDCARD_HOSTS = frozenset({"", "0.0.0.0", "::"})
TOKEN_HEADER = "X-Avil-Token"
TOKEN_COOKIE = "avil_teleop_token"  # not the labeler's `avil_token`: cookies ignore the port
TOKEN_QUERY = "token"
MIN_TOKEN_CHARS = 16
_TOKEN_PATTERN = re.compile(rf"[A-Za-z0-9._~-]{{{MIN_TOKEN_CHARS},}}")


class RequestHeaders(Protocol):
    """The part of `websockets.datastructures.Headers` the policy reads."""

    def get_all(self, key: str) -> list[str]: ...


@dataclass(frozen=True)
class Refusal:
    """Why a request is answered with an error instead of the page."""

    status: HTTPStatus
    reason: str


@dataclass(frozen=True)
class AccessPolicy:
    """The `Host` values, origins and token a request must match (see the module docstring)."""

    hosts: frozenset[str]  # lower-case `Host` values: `name:port`, bracketed IPv6 literals
    token: str | None = None

    @classmethod
    def for_server(
        cls, bind_host: str, port: int, public_hosts: Iterable[str] = (), token: str | None = None
    ) -> AccessPolicy:
        """The policy of a server bound to `bind_host:port`, reached also as `public_hosts`
        (the token is checked where it is configured: `check_token`)."""
        names = allowed_host_names(bind_host, public_hosts)
        hosts = {f"{name}:{port}" for name in names}
        if port == 80:  # browsers leave the default port out of Host and Origin
            hosts |= names
        return cls(frozenset(hosts), token)

    @property
    def origins(self) -> frozenset[str]:
        return frozenset(f"http://{host}" for host in self.hosts)

    def refusal(self, path: str, headers: RequestHeaders) -> Refusal | None:
        """Why the request for `path` (with its query) is refused, or None if it may pass."""
        host = headers.get_all("Host")
        if len(host) != 1 or host[0].lower() not in self.hosts:
            return Refusal(HTTPStatus.BAD_REQUEST, "the Host header does not name this server")
        origin = headers.get_all("Origin")
        if origin and (len(origin) != 1 or origin[0].lower() not in self.origins):
            return Refusal(HTTPStatus.FORBIDDEN, "requests from other origins are refused")
        if self.token is None:
            return None
        query_tokens = _query_tokens(path)
        if len(query_tokens) > 1:
            return Refusal(HTTPStatus.BAD_REQUEST, "the token parameter is given more than once")
        offered = [*query_tokens, *headers.get_all(TOKEN_HEADER)]
        if not offered:
            offered = _cookie_values(headers.get_all("Cookie"), TOKEN_COOKIE)
        if not offered or not all(self._is_token(value) for value in offered):
            return Refusal(HTTPStatus.UNAUTHORIZED, "a valid token is required")
        return None

    def token_cookie(self, path: str) -> str | None:
        """The `Set-Cookie` value for a passed request whose query carries the token, so the
        page's later requests (its files, its WebSocket) carry it too; None otherwise."""
        if self.token is None or not _query_tokens(path):
            return None
        return f"{TOKEN_COOKIE}={self.token}; HttpOnly; SameSite=Strict; Path=/"

    def _is_token(self, offered: str) -> bool:
        assert self.token is not None
        # backslashreplace encodes every str (lone surrogates from undecodable bytes too);
        # a token has no backslash, so a replaced character never matches.
        return hmac.compare_digest(
            offered.encode("utf-8", "backslashreplace"), self.token.encode("ascii")
        )


def check_token(token: str) -> None:
    """Refuse a token that is short or would need escaping in a URL or a cookie."""
    if not _TOKEN_PATTERN.fullmatch(token):
        raise ValueError(
            f"--token: needs at least {MIN_TOKEN_CHARS} characters of A-Z a-z 0-9 . _ ~ -"
        )


def is_loopback(host: str) -> bool:
    """Whether binding `host` keeps the server on this machine."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def allowed_host_names(bind_host: str, public_hosts: Iterable[str] = ()) -> frozenset[str]:
    """Names a browser may use for this server, as `Host` spells them (IPv6 in brackets):
    the loopback names, the bound address (for a wildcard, this machine's name and the
    addresses it resolves to) and the public names given."""
    names = {*LOOPBACK_NAMES, *public_hosts}
    names |= machine_names() if bind_host in WILDCARD_HOSTS else {bind_host}
    return frozenset(_host_form(name) for name in names)


def machine_names() -> set[str]:
    """This machine's host name and the addresses the resolver gives for it."""
    name = socket.gethostname()
    try:
        infos = socket.getaddrinfo(name, None, type=socket.SOCK_STREAM)
    except OSError:
        return {name}
    return {name, *(str(info[4][0]) for info in infos)}


def page_url(
    bind_host: str, port: int, public_hosts: Iterable[str] = (), token: str | None = None
) -> str:
    """The URL to open: the bound address (a public name or this machine's name for a
    wildcard), the port, and the token when there is one."""
    public = list(public_hosts)
    host = bind_host
    if bind_host in WILDCARD_HOSTS:
        host = public[0] if public else socket.gethostname()
    query = "" if token is None else f"?{TOKEN_QUERY}={quote(token, safe='')}"
    return f"http://{_host_form(host)}:{port}/{query}"


def _host_form(name: str) -> str:
    name = name.lower().strip("[]")
    return f"[{name}]" if ":" in name else name


def _query_tokens(path: str) -> list[str]:
    query = path.partition("?")[2].partition("#")[0]
    return parse_qs(query, keep_blank_values=True, errors="surrogateescape").get(TOKEN_QUERY, [])


def _cookie_values(headers: list[str], name: str) -> list[str]:
    values = []
    for header in headers:
        cookie = SimpleCookie()
        try:
            cookie.load(header)
        except CookieError:
            continue
        if name in cookie:
            values.append(cookie[name].value)
    return values
