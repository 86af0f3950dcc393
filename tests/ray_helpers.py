"""A real Ray head for the tests: `ray start --head --block` in a child process."""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

HEAD_START_TIMEOUT_S = 60.0
HEAD_STOP_TIMEOUT_S = 30.0
TOKEN_PATH_VARIABLE = "RAY_AUTH_TOKEN_PATH"
# One token for every head of the test run: Ray keeps the token it first loads.
_TOKEN = secrets.token_hex(32)


def free_port() -> int:
    """A localhost TCP port nothing listens on (bound, then released)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@contextmanager
def ray_head(num_cpus: int = 2) -> Iterator[str]:
    """Start a head of `num_cpus` CPUs and yield its address (HOST:PORT). Its session files
    live in a folder of its own, so no other Ray of this machine is found or touched; on exit
    the `ray start` process is terminated, and it stops every process it started.

    Ray starts with token authentication on: the head gets the run's token in its folder,
    and this process points `RAY_AUTH_TOKEN_PATH` at it while the head runs, as a user
    copies the head's token to the machine that drives the cluster."""
    port = free_port()
    temp_dir = Path(tempfile.mkdtemp(prefix="ray"))  # short: Ray's socket paths must fit
    log_path = temp_dir / "head.log"
    token_path = temp_dir / "auth_token"
    token_path.write_text(_TOKEN)
    token_before = os.environ.get(TOKEN_PATH_VARIABLE)
    os.environ[TOKEN_PATH_VARIABLE] = str(token_path)
    try:
        with open(log_path, "w") as log:
            head = subprocess.Popen(
                [
                    sys.executable, "-m", "ray.scripts.scripts", "start", "--head", "--block",
                    f"--port={port}", f"--num-cpus={num_cpus}", "--include-dashboard=false",
                    f"--temp-dir={temp_dir}", "--disable-usage-stats",
                ],
                stdout=log,
                stderr=subprocess.STDOUT,
                env={**os.environ, "RAY_ADDRESS": ""},
            )  # fmt: skip
        try:
            deadline = time.monotonic() + HEAD_START_TIMEOUT_S
            while "Ray runtime started" not in log_path.read_text():
                if head.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"the Ray head did not start:\n{log_path.read_text()}")
                time.sleep(0.2)
            yield f"127.0.0.1:{port}"
        finally:
            head.terminate()
            try:
                head.wait(HEAD_STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                head.kill()
                head.wait()
    finally:
        shutil.rmtree(temp_dir, ignore_errors=True)
        if token_before is None:
            os.environ.pop(TOKEN_PATH_VARIABLE, None)
        else:
            os.environ[TOKEN_PATH_VARIABLE] = token_before
