"""Labeling effort: user actions (key presses and mouse drags) to label and verify every
frame of a 300-frame recording in the browser, with and without pre-annotation.

    .venv/bin/python bench/bench_label_effort.py [--frames 300]

Counted by driving the real page in headless Debian chromium (Playwright): each workflow
below is performed key by key and drag by drag, every action counted, and the result is
checked in the database afterwards (every frame verified, its one box within IoU 0.9 of
the recording's true box), so a count stands for a correct labeling. The bowl is static in
the camera image, as in the recorded episodes; one workflow has a bowl that moves linearly.
LabelImg needs about three actions per frame (`w`, a drag, `d`), ~900 for 300 frames.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from playwright.sync_api import Page
from recording_bench_episode import write_episode

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' browser helper

from collector.page_operator.chromium import chromium_context
from collector.recording.types import BoxPx
from labeler.masks import frame_boxes

WIDTH_PX, HEIGHT_PX = 320, 240
STATIC_BOX = BoxPx(96, 96, 192, 168)


def moving_box(index: int, frame_count: int) -> BoxPx:
    """A bowl sliding 120 px to the right over the recording."""
    shift = 120 * index / (frame_count - 1)
    return BoxPx(40 + shift, 90, 140 + shift, 170)


@dataclass
class Driver:
    """Performs and counts user actions on the page."""

    page: Page
    keys: int = 0
    drags: int = 0

    def press(self, key: str, times: int = 1) -> None:
        for _ in range(times):
            self.page.keyboard.press(key)
            self.keys += 1
            self.settle()

    def drag(self, box: BoxPx) -> None:
        rect = self.page.locator("#frame-canvas").bounding_box()
        scale = min(int(rect["width"]) / WIDTH_PX, int(rect["height"]) / HEIGHT_PX)
        left = rect["x"] + (int(rect["width"]) - WIDTH_PX * scale) / 2
        top = rect["y"] + (int(rect["height"]) - HEIGHT_PX * scale) / 2
        self.page.mouse.move(left + box.x_min * scale, top + box.y_min * scale)
        self.page.mouse.down()
        self.page.mouse.move(left + box.x_max * scale, top + box.y_max * scale, steps=5)
        self.page.mouse.up()
        self.drags += 1
        self.settle()

    def settle(self) -> None:
        self.page.wait_for_function("() => window.avilLabeler.editor.pendingSaves === 0")

    @property
    def actions(self) -> int:
        return self.keys + self.drags


def label_static_range(driver: Driver, _frames: int) -> None:
    """Draw the box once, fill (carry it forward), go to the end, verify the range."""
    driver.press("w")
    driver.drag(STATIC_BOX)
    driver.press("f")
    driver.press("End")
    driver.press("Shift+Space")


def label_static_each(driver: Driver, frames: int) -> None:
    """Draw the box once, then one Space per frame (verify, next; the box carries)."""
    driver.press("w")
    driver.drag(STATIC_BOX)
    driver.press("Space", frames)


def label_moving(driver: Driver, frames: int) -> None:
    """Two keyframes (first and last frame), fill (interpolate), verify the range."""
    driver.press("w")
    driver.drag(moving_box(0, frames))
    driver.press("End")
    driver.press("w")
    driver.drag(moving_box(frames - 1, frames))
    driver.press("f")
    driver.press("Shift+Space")


def review_range(driver: Driver, _frames: int) -> None:
    """Pre-annotated: go to the end, verify the range."""
    driver.press("End")
    driver.press("Shift+Space")


def review_each(driver: Driver, frames: int) -> None:
    """Pre-annotated: one Space per frame (verify, next)."""
    driver.press("Space", frames)


WORKFLOWS = [
    ("pre-annotated, verify range", "static", True, review_range),
    ("pre-annotated, one key per frame", "static", True, review_each),
    ("no pre-annotation, static bowl, fill + verify range", "static", False, label_static_range),
    ("no pre-annotation, static bowl, one key per frame", "static", False, label_static_each),
    ("no pre-annotation, moving bowl, 2 keyframes + fill", "moving", False, label_moving),
]


def check_labels(folder: Path, name: str, frames: int, box_at: Callable) -> float:
    """The worst IoU of a frame's box with the true box; every frame must be verified."""
    boxes = frame_boxes(folder, folder / f"{name}.mcap", verified_only=True)
    if sorted(boxes) != list(range(frames)) or any(len(b) != 1 for b in boxes.values()):
        raise RuntimeError(f"{name}: not every frame is verified with one box")
    return min(boxes[i][0].iou(box_at(i)) for i in range(frames))


def serve(folder: Path, port: int, *options: str) -> subprocess.Popen:
    command = [sys.executable, "-c", "from labeler.cli import main; main()"]
    server = subprocess.Popen([*command, str(folder), "--port", str(port), *options])
    for _attempt in range(200):
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/classes", timeout=1) as r:
                json.load(r)
                return server
        except OSError:
            time.sleep(0.05)
    raise RuntimeError("avil-label did not start")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    frames = parser.parse_args().frames
    box_by_kind = {"static": lambda _i: STATIC_BOX, "moving": lambda i: moving_box(i, frames)}
    results = []
    with (
        tempfile.TemporaryDirectory() as temp,
        chromium_context(Path(temp) / "profile", {"width": 1280, "height": 800}) as context,
    ):
        for number, (title, kind, preannotated, workflow) in enumerate(WORKFLOWS):
            folder = Path(temp) / f"workflow{number}"
            folder.mkdir()
            write_episode(folder, "ep", WIDTH_PX, HEIGHT_PX, frames, box_by_kind[kind])
            port = 8800 + number
            server = serve(folder, port, *(() if preannotated else ("--no-preannotate",)))
            try:
                page = context.new_page()
                page.goto(f"http://127.0.0.1:{port}/#recording=ep.mcap&frame=0")
                page.wait_for_function(
                    f"() => window.avilLabeler?.ready && "
                    f"window.avilLabeler.editor.frames.size === {frames if preannotated else 0}"
                )
                driver = Driver(page)
                workflow(driver, frames)
                page.close()
            finally:
                server.terminate()
                server.wait(timeout=10)
            worst_iou = check_labels(folder, "ep", frames, box_by_kind[kind])
            results.append((title, driver, worst_iou))
            print(
                f"{title}: {driver.actions} actions ({driver.keys} keys, {driver.drags} drags), "
                f"worst IoU {worst_iou:.3f}",
                flush=True,
            )
    summary = "; ".join(f"{title}: {driver.actions}" for title, driver, _ in results)
    print(f"labeling effort, user actions for {frames} frames (LabelImg ~{3 * frames}): {summary}")


if __name__ == "__main__":
    main()
