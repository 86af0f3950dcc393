"""`LabelerConfig`: what the labeler server serves and how it is reached."""

from __future__ import annotations

import ipaddress
import re
from dataclasses import dataclass
from pathlib import Path

from labeler.host_addresses import machine_addresses
from labeler.sqlite_store import default_db_path

LOOPBACK_HOST = "127.0.0.1"
MIN_TOKEN_CHARS = 16
_TOKEN = re.compile(r"[A-Za-z0-9._~-]+")  # URL-safe: the same in a query, a header, a cookie
_HOST_LABEL = re.compile(r"[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?")  # one DNS label
_MAX_HOST_NAME_CHARS = 253


@dataclass(frozen=True)
class LabelerConfig:
    recordings_folder: Path
    host: str = LOOPBACK_HOST  # the address the server binds; requests must name it in Host
    port: int = 8765
    token: str | None = None  # required from every request when set; needed off loopback
    max_body_bytes: int = 4 * 1024 * 1024  # larger request bodies get 413
    db_path: Path | None = None  # None: `default_db_path(recordings_folder)`
    export_folder: Path | None = None  # None: `<recordings_folder>/exports`
    preannotate_on_open: bool = True  # the page pre-annotates a never-labeled recording it opens
    public_hosts: tuple[str, ...] = ()  # more names requests may give in Host (`--public-host`)

    def __post_init__(self) -> None:
        if self.token is not None and (problem := token_problem(self.token)) is not None:
            raise ValueError(problem)
        for name in self.public_hosts:
            if (problem := host_name_problem(name)) is not None:
                raise ValueError(problem)

    @property
    def database(self) -> Path:
        return self.db_path or default_db_path(self.recordings_folder)

    @property
    def exports(self) -> Path:
        return self.export_folder or self.recordings_folder / "exports"

    @property
    def allowed_hosts(self) -> frozenset[str]:
        """`Host` header values the server answers (anything else may be DNS rebinding):
        the bound address, `localhost` on loopback, every address of the machine when bound
        to all of them (`0.0.0.0`, `::`), and the public host names; each with and without
        the port."""
        names = {self.host, *self.public_hosts}
        if is_loopback(self.host):
            names.add("localhost")
        if is_every_interface(self.host):
            names |= {"localhost", *machine_addresses()}
        bracketed = {url_host(name) for name in names}
        return frozenset(bracketed | {f"{name}:{self.port}" for name in bracketed})

    @property
    def page_url(self) -> str:
        """The page's address: on the first public host name if there is one."""
        host = self.public_hosts[0] if self.public_hosts else self.host
        query = "" if self.token is None else f"?token={self.token}"
        return f"http://{url_host(host)}:{self.port}/{query}"


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def is_every_interface(host: str) -> bool:
    """Whether binding `host` listens on every interface (`0.0.0.0`, `::`)."""
    try:
        return ipaddress.ip_address(host).is_unspecified
    except ValueError:
        return False


def url_host(host: str) -> str:
    """`host` as a URL and the `Host` header write it: IPv6 addresses in brackets."""
    return f"[{host}]" if ":" in host else host


def token_problem(token: str) -> str | None:
    """Why `token` cannot be a token, or None: tokens are URL-safe ASCII, so a query, a
    header and a cookie carry the same bytes."""
    if not _TOKEN.fullmatch(token):
        return "the token takes letters, digits and . _ ~ - only"
    return None


def host_name_problem(name: str) -> str | None:
    """Why `name` cannot be a public host name, or None: a DNS name or an IP address."""
    try:
        ipaddress.ip_address(name)
        return None
    except ValueError:
        pass
    labels = name.removesuffix(".").split(".")
    if len(name) > _MAX_HOST_NAME_CHARS or not all(map(_HOST_LABEL.fullmatch, labels)):
        return f"{name!r} is not a host name or IP address"
    return None
