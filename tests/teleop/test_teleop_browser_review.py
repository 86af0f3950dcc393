"""In a real headless Chromium: record, stop, review with the score, trim, save, list, delete.

The arm is moved with a joint's number box (the fine-adjustment sliders), so the episode has
a still start, a motion and an idle tail; every wait is on what the page shows.
"""

from __future__ import annotations

import re
import time

import pytest
from playwright.sync_api import Locator, Page

from collector.recording.reader import open_recording
from collector.recording.verify import verify_recording
from collector.teleop.server import TeleopServer
from collector.teleop.session import EpisodeState
from tests.teleop_browser_helpers import (
    open_teleop_page,
    wait_for,
)

VIEWPORT = {"width": 1000, "height": 800}
PAGE_TIMEOUT_MS = 60_000  # WebGL on the CPU of a busy machine: a frame every few 100 ms
TRIMMED_START_FRAME = 3


def number_box(page: Page, label: str) -> Locator:
    """The number box beside the slider labelled `label`."""
    slider_id = page.locator("label", has_text=re.compile(f"^{re.escape(label)}$")).get_attribute(
        "for"
    )
    return page.locator(f'[id="{slider_id}"] + div input')


def click_below_the_status(locator: Locator) -> None:
    """Click what lies below the status, whose lines come and go at its rate: the layout
    there is never still for the two frames Playwright waits for, so the click goes where
    the element is now."""
    locator.scroll_into_view_if_needed(timeout=PAGE_TIMEOUT_MS)
    locator.click(force=True, timeout=PAGE_TIMEOUT_MS)


def shown(page: Page, text: str) -> float:
    """Wait until `text` is on the page; return how long that took (s)."""
    started_s = time.perf_counter()
    page.get_by_text(text).first.wait_for(timeout=PAGE_TIMEOUT_MS)
    return time.perf_counter() - started_s


@pytest.mark.browser
def test_record_review_trim_save_list_and_delete_from_the_page(
    server: TeleopServer, page: Page
) -> None:
    open_teleop_page(page, server)
    session = server.session
    page.keyboard.press("r")
    print(f"R to the status saying so: {shown(page, 'waiting for the spoon to move'):.2f} s")
    wait_for(lambda: session.state is EpisodeState.RECORDING, "recording to start")

    click_below_the_status(page.get_by_text("Joints (fine adjustment)"))
    number_box(page, "wrist_3_joint (rad)").fill("0.4")
    wait_for(lambda: not session.waiting_for_motion, "the arm to move")
    recorded_s = session.station.time_s
    wait_for(lambda: session.station.time_s > recorded_s + 2.0, "an idle tail after the move")

    page.get_by_role("button", name="Stop recording [R]").click(timeout=PAGE_TIMEOUT_MS)
    wait_for(lambda: session.state is EpisodeState.REVIEW, "recording to stop")
    review = session.review
    assert review is not None and review.default.last < review.frame_count - 30
    print(f"Stop to the review's score: {shown(page, 'Score: automatic'):.2f} s")
    shown(page, f"Keeping frames 0-{review.default.last} of 0-{review.frame_count - 1}")

    number_box(page, "Frame").fill(str(TRIMMED_START_FRAME))
    wait_for(lambda: server.gui.review_frame.value == TRIMMED_START_FRAME, "the frame slider")
    page.get_by_role("button", name="Start here").click(timeout=PAGE_TIMEOUT_MS)
    shown(page, f"Keeping frames {TRIMMED_START_FRAME}-{review.default.last}")
    kept = review.kept

    page.keyboard.press("k")
    wait_for(lambda: session.last_saved is not None, "the episode to be saved")
    path = session.last_saved
    assert path is not None
    print(f"K to the episode in the list: {shown(page, path.name):.2f} s")
    shown(page, "1 episode")
    report = verify_recording(path)
    assert report.ok, report.problems
    with open_recording(path) as recording:
        assert len(recording) == kept.count and recording.frame_number(0) == kept.first

    click_below_the_status(page.get_by_role("button", name="Delete episode…"))
    page.get_by_text("this cannot be undone").wait_for(timeout=PAGE_TIMEOUT_MS)
    assert path.exists()  # nothing happens before the confirmation
    page.get_by_role("button", name="Delete", exact=True).click(timeout=PAGE_TIMEOUT_MS)
    wait_for(lambda: not path.exists(), "the episode to be deleted")
    shown(page, "0 episodes")
    assert list(server.config.session.folder.iterdir()) == []
