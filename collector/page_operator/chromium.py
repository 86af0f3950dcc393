"""Headless Debian Chromium driven by Playwright, for the page operator, the browser tests and
benchmarks.

Playwright's own browser download fails offline, so it drives the Debian `chromium`
package with flags that keep it off the network. Without a GPU the page's WebGL is drawn on
the CPU: by Mesa's llvmpipe through ANGLE's EGL backend where Mesa's EGL is installed (it
is wherever MuJoCo renders offscreen with EGL), otherwise by Chromium's own SwiftShader.
On two cores llvmpipe draws the teleop page about twice as fast as SwiftShader.
A missing browser is an error, never a skip: `./dev test` installs it.
"""

from __future__ import annotations

import ctypes.util
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from playwright.sync_api import BrowserContext, sync_playwright

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# WebGL through ANGLE on the system's EGL: Mesa's llvmpipe without a GPU.
MESA_WEBGL_ARGS = ["--use-gl=angle", "--use-angle=gl-egl", "--ignore-gpu-blocklist"]
SWIFTSHADER_WEBGL_ARGS = ["--disable-gpu", "--enable-unsafe-swiftshader"]


def webgl_args() -> list[str]:
    """The flags that pick the browser's WebGL renderer: Mesa's EGL if the system has it."""
    return MESA_WEBGL_ARGS if ctypes.util.find_library("EGL_mesa") else SWIFTSHADER_WEBGL_ARGS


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
            args=[*CHROMIUM_ARGS, *webgl_args()],
            headless=True,
            viewport=viewport,
        )
        try:
            yield context
        finally:
            context.close()
