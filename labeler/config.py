"""`LabelerConfig`: what the labeler server serves and how it is reached."""

from __future__ import annotations

import ipaddress
from dataclasses import dataclass
from pathlib import Path

from labeler.sqlite_store import default_db_path

LOOPBACK_HOST = "127.0.0.1"
MIN_TOKEN_CHARS = 16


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

    @property
    def database(self) -> Path:
        return self.db_path or default_db_path(self.recordings_folder)

    @property
    def exports(self) -> Path:
        return self.export_folder or self.recordings_folder / "exports"

    @property
    def allowed_hosts(self) -> frozenset[str]:
        """`Host` header values the server answers (anything else may be DNS rebinding)."""
        names = {self.host, *(("localhost",) if is_loopback(self.host) else ())}
        bracketed = {f"[{name}]" if ":" in name else name for name in names}
        return frozenset(bracketed | {f"{name}:{self.port}" for name in bracketed})


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
