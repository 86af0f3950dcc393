"""Fixtures of the browser tests: a started teleop server and a Chromium page.

A module sets `VIEWPORT` to size its page (the default: 1000 x 640 px)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Page

from collector.teleop.server import TeleopServer
from tests.teleop_browser_helpers import chromium_page, running_teleop_server

DEFAULT_VIEWPORT = {"width": 1000, "height": 640}


@pytest.fixture
def server(tmp_path: Path) -> Iterator[TeleopServer]:
    with running_teleop_server(tmp_path) as teleop:
        yield teleop


@pytest.fixture
def page(request: pytest.FixtureRequest) -> Iterator[Page]:
    with chromium_page(getattr(request.module, "VIEWPORT", DEFAULT_VIEWPORT)) as browser_page:
        yield browser_page
