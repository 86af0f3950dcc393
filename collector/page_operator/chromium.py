"""Headless Debian Chromium driven by Playwright, for the page operator, the browser tests and
benchmarks.

Playwright's own browser download fails offline, so it drives the Debian
`chromium` package with flags that keep it off the network and let SwiftShader run WebGL.
A missing browser is an error, never a skip: `./dev test` installs it.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from playwright.sync_api import BrowserContext, sync_playwright

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
]


@contextmanager
def chromium_context(profile: Path, viewport: dict[str, int]) -> Iterator[BrowserContext]:
    """A fresh headless browser context with its profile in `profile`."""
    executable = shutil.which("chromium")
    if executable is None:
        raise RuntimeError("the Debian chromium package is needed (apt-get install chromium)")
    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            profile,
            executable_path=executable,
            args=CHROMIUM_ARGS,
            headless=True,
            viewport=viewport,
        )
        try:
            yield context
        finally:
            context.close()
