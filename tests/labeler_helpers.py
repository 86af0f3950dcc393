"""Shared pieces of the labeler tests: a real app over a folder of synthetic recordings,
and a real server process on loopback."""

from __future__ import annotations

import socket
import subprocess
import sys
import threading
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import uvicorn
from fastapi.testclient import TestClient

from labeler.app import create_app
from labeler.config import LabelerConfig
from labeler.label_store import LabelStore

HOST = "127.0.0.1"
PORT = 8765
BASE_URL = f"http://{HOST}:{PORT}"


def box(x_min: float, y_min: float, x_max: float, y_max: float, **overrides: Any) -> dict:
    values = {"x_min": x_min, "y_min": y_min, "x_max": x_max, "y_max": y_max}
    return {**values, "class_name": "bowl", "source": "hand", **overrides}


def save_body(boxes: list[dict], base_version: int, verified: bool = False) -> dict:
    return {"boxes": boxes, "verified": verified, "base_version": base_version}


@contextmanager
def labeler_client(
    folder: Path, store: LabelStore | None = None, **config: Any
) -> Iterator[TestClient]:
    """The real app, started and stopped, with requests addressed to 127.0.0.1:8765; its
    labels in `store`, or in the folder's SQLite file without one."""
    app = create_app(LabelerConfig(folder, HOST, PORT, **config), store)
    with TestClient(app, base_url=BASE_URL) as client:
        yield client


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind((HOST, 0))
        return probe.getsockname()[1]


@contextmanager
def uvicorn_server(config: LabelerConfig) -> Iterator[None]:
    """The real app served by uvicorn at `config.host:config.port`, in a thread of the test
    process, until the block ends."""
    server = uvicorn.Server(
        uvicorn.Config(create_app(config), host=config.host, port=config.port, log_level="warning")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline_s = time.monotonic() + SERVER_START_TIMEOUT_S
    while not server.started:
        if not thread.is_alive() or time.monotonic() > deadline_s:
            raise RuntimeError(f"uvicorn did not start serving on {config.host}:{config.port}")
        time.sleep(0.02)
    try:
        yield
    finally:
        server.should_exit = True
        thread.join(timeout=10)


@contextmanager
def labeler_server(folder: Path, *options: str) -> Iterator[tuple[subprocess.Popen, str]]:
    """`avil-label folder` as its own process on a free loopback port: (process, base URL)."""
    port = free_port()
    command = [sys.executable, "-c", "from labeler.cli import main; main()"]
    process = subprocess.Popen([*command, str(folder), "--port", str(port), *options])
    base_url = f"http://{HOST}:{port}"
    try:
        _wait_until_serving(base_url, process)
        yield process, base_url
    finally:
        if process.poll() is None:
            process.terminate()
        process.wait(timeout=10)


SERVER_START_TIMEOUT_S = 60.0  # imports alone took over 10 s on a loaded 2-core machine


def _wait_until_serving(base_url: str, process: subprocess.Popen) -> None:
    deadline_s = time.monotonic() + SERVER_START_TIMEOUT_S
    while time.monotonic() < deadline_s:
        if process.poll() is not None:
            raise RuntimeError(f"avil-label exited with {process.returncode}")
        try:
            with urllib.request.urlopen(f"{base_url}/api/classes", timeout=1):
                return
        except OSError:
            time.sleep(0.05)
    raise RuntimeError(f"avil-label did not start serving in {SERVER_START_TIMEOUT_S:g} s")
