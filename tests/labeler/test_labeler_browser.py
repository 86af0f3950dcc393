"""The real page in headless Debian chromium: draw with the mouse, use the keys, reload."""

from __future__ import annotations

import json
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

from collector.page_operator.chromium import chromium_context
from tests.labeler_helpers import box, labeler_server
from tests.recording_helpers import write_episode

pytestmark = pytest.mark.browser

ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts"
SCRIPT_CLASS = '<img src=x onerror="window.injected=1">'


@pytest.fixture
def browser_context(tmp_path: Path) -> Iterator:
    with chromium_context(tmp_path / "profile", {"width": 1280, "height": 800}) as context:
        yield context


def api_json(base_url: str, path: str, method: str = "GET", body: dict | None = None) -> dict:
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(
        f"{base_url}{path}", data=data, method=method, headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(request, timeout=10) as response:
        return json.load(response)


def open_page(context, base_url: str, hash_part: str = ""):
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("dialog", lambda dialog: errors.append(f"dialog: {dialog.message}"))
    page.goto(f"{base_url}/{hash_part}")
    page.wait_for_function("() => window.avilLabeler && window.avilLabeler.ready")
    return page, errors


def wait_saved(page) -> None:
    page.wait_for_function("() => window.avilLabeler.editor.pendingSaves === 0")


def test_draw_keys_reload_and_conflict(tmp_path: Path, browser_context) -> None:
    recordings = tmp_path / "recordings"
    recordings.mkdir()
    write_episode(recordings, "ep", range(20))
    with labeler_server(recordings, "--no-preannotate") as (_process, base_url):
        api_json(base_url, "/api/classes", "PUT", {"classes": ["bowl", SCRIPT_CLASS]})
        page, errors = open_page(browser_context, base_url)
        page.click("#recordings tbody tr")
        page.wait_for_function("() => window.avilLabeler.editor.name === 'ep.mcap'")
        assert page.locator("#classes li").nth(1).text_content().startswith(f"2: {SCRIPT_CLASS}")

        # w, then a mouse drag: a box in image pixels under the dragged rectangle
        rect = page.locator("#frame-canvas").bounding_box()
        scale = min(int(rect["width"]) / 320, int(rect["height"]) / 240)
        left = rect["x"] + (int(rect["width"]) - 320 * scale) / 2
        top = rect["y"] + (int(rect["height"]) - 240 * scale) / 2
        page.keyboard.press("w")
        page.mouse.move(left + 40 * scale, top + 30 * scale)
        page.mouse.down()
        page.mouse.move(left + 160 * scale, top + 150 * scale, steps=6)
        page.mouse.up()
        wait_saved(page)
        drawn = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]["0"]
        assert drawn["version"] == 1 and drawn["boxes"][0]["source"] == "hand"
        corners = [drawn["boxes"][0][k] for k in ("x_min", "y_min", "x_max", "y_max")]
        assert corners == pytest.approx([40, 30, 160, 150], abs=1.0)

        page.keyboard.press("ArrowRight")  # the new box is selected: nudge it 1 px
        page.keyboard.press("d")  # frame 1: the box carries forward
        page.keyboard.press("Space")  # verify frame 1, go to frame 2 (carried again)
        page.keyboard.press("Tab")
        page.keyboard.press("Delete")  # frame 2: no box
        page.keyboard.press("Control+z")  # undo the delete
        page.keyboard.press("Control+s")
        wait_saved(page)
        frames = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]
        assert frames["0"]["boxes"][0]["x_min"] == pytest.approx(corners[0] + 1)
        assert frames["1"]["verified"] and frames["1"]["boxes"][0]["source"] == "carried"
        assert len(frames["2"]["boxes"]) == 1 and not frames["2"]["verified"]
        assert page.text_content("#frame-label") == "frame 3 / 20"

        page.keyboard.press("?")
        assert page.locator("#help").is_visible()
        assert "Ctrl+V" in page.text_content("#help") and "Shift+Space" in page.text_content(
            "#help"
        )
        page.keyboard.press("Escape")
        assert not page.locator("#help").is_visible()

        page.reload()
        page.wait_for_function("() => window.avilLabeler && window.avilLabeler.ready")
        assert page.text_content("#frame-label") == "frame 3 / 20"
        page.keyboard.press("Home")
        assert page.evaluate("window.avilLabeler.editor.current.boxes.length") == 1
        assert "1 box" in page.text_content("#frame-flags")
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "labeler_browser.png"))

        # a second tab saves frame 0 first: this tab's stale edit shows a conflict
        other, other_errors = open_page(browser_context, base_url, "#recording=ep.mcap&frame=0")
        other.keyboard.press("Tab")
        other.keyboard.press("Delete")
        wait_saved(other)
        page.keyboard.press("Tab")
        page.keyboard.press("ArrowDown")
        page.wait_for_selector("#conflict:not([hidden])")
        assert "changed elsewhere" in page.text_content("#conflict-text")
        assert (
            api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]["0"]["boxes"] == []
        )
        page.click("#conflict-mine")
        wait_saved(page)
        assert (
            len(api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]["0"]["boxes"])
            == 1
        )

        assert page.evaluate("window.injected === undefined")
        assert errors == [] and other_errors == []


def test_a_recording_opens_pre_annotated_and_verifies_one_key_per_frame(
    tmp_path: Path, browser_context
) -> None:
    write_episode(tmp_path, "ep", range(6))
    with labeler_server(tmp_path) as (_process, base_url):
        page, errors = open_page(browser_context, base_url, "#recording=ep.mcap&frame=0")
        page.wait_for_function("() => window.avilLabeler.editor.frames.size === 6")
        for _frame in range(3):
            page.keyboard.press("Space")
        wait_saved(page)
        frames = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]
        assert [frames[str(i)]["verified"] for i in range(6)] == [True] * 3 + [False] * 3
        assert [b["source"] for b in frames["0"]["boxes"]] == ["pre"]
        assert frames["4"]["boxes"] == []  # the helper's bowl is out of view at frame 4
        page.keyboard.press("End")
        page.keyboard.press("Shift+Space")
        page.wait_for_function("() => window.avilLabeler.editor.frame(5).verified")
        frames = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]
        assert all(frames[str(i)]["verified"] for i in range(6))
        assert errors == []


def test_duplicate_classes_copy_previous_jumps_and_60_undo_steps(
    tmp_path: Path, browser_context
) -> None:
    write_episode(tmp_path, "ep", range(8))
    with labeler_server(tmp_path, "--no-preannotate") as (_process, base_url):
        api_json(base_url, "/api/classes", "PUT", {"classes": ["bowl", "cup"]})
        api_json(
            base_url,
            "/api/recordings/ep.mcap/frames/0",
            "PUT",
            {"boxes": [box(20, 20, 60, 60)], "verified": False, "base_version": 0},
        )
        page, errors = open_page(browser_context, base_url, "#recording=ep.mcap&frame=0")
        page.keyboard.press("Tab")
        page.keyboard.press("Control+d")  # duplicate: the copy is selected
        page.keyboard.press("2")  # class cup for the copy
        wait_saved(page)
        frame_0 = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]["0"]
        assert [b["class_name"] for b in frame_0["boxes"]] == ["bowl", "cup"]
        assert frame_0["boxes"][1]["x_min"] == 30.0

        page.keyboard.press("c")  # carry-forward off: d arrives at an empty frame
        page.keyboard.press("d")
        page.keyboard.press("Control+v")  # copy the previous frame's boxes
        wait_saved(page)
        frames = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]
        assert [b["class_name"] for b in frames["1"]["boxes"]] == ["bowl", "cup"]
        page.keyboard.press("n")  # next unlabeled frame
        assert page.text_content("#frame-label") == "frame 3 / 8"
        page.keyboard.press("Home")
        page.keyboard.press("u")  # next unverified frame after frame 0
        assert page.text_content("#frame-label") == "frame 2 / 8"

        page.keyboard.press("Home")
        page.keyboard.press("Tab")
        for _step in range(60):
            page.keyboard.press("ArrowRight")
        wait_saved(page)
        boxes = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]["0"]["boxes"]
        assert boxes[0]["x_min"] == 80.0
        for _step in range(60):
            page.keyboard.press("Control+z")
        wait_saved(page)
        boxes = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]["0"]["boxes"]
        assert boxes[0]["x_min"] == 20.0
        for _step in range(3):
            page.keyboard.press("Control+y")
        wait_saved(page)
        boxes = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]["0"]["boxes"]
        assert boxes[0]["x_min"] == 23.0
        assert errors == []


def test_zoom_resize_and_move_with_the_mouse(tmp_path: Path, browser_context) -> None:
    write_episode(tmp_path, "ep", range(3))
    with labeler_server(tmp_path, "--no-preannotate") as (_process, base_url):
        api_json(
            base_url,
            "/api/recordings/ep.mcap/frames/0",
            "PUT",
            {"boxes": [box(100, 80, 180, 160)], "verified": False, "base_version": 0},
        )
        page, errors = open_page(browser_context, base_url, "#recording=ep.mcap&frame=0")
        page.keyboard.press("+")
        page.keyboard.press("+")  # zoom 1.25² about the canvas centre
        rect = page.locator("#frame-canvas").bounding_box()
        width, height = int(rect["width"]), int(rect["height"])
        fit = min(width / 320, height / 240)
        zoom = 1.25**2
        scale = fit * zoom
        centre_x, centre_y = width / 2, height / 2
        left = centre_x - (centre_x - (width - 320 * fit) / 2) * zoom
        top = centre_y - (centre_y - (height - 240 * fit) / 2) * zoom

        def screen(x: float, y: float) -> tuple[float, float]:
            return rect["x"] + left + x * scale, rect["y"] + top + y * scale

        page.mouse.click(*screen(140, 120))  # select the box
        page.mouse.move(*screen(180, 160))  # its bottom-right corner handle
        page.mouse.down()
        page.mouse.move(*screen(200, 170), steps=4)
        page.mouse.up()
        wait_saved(page)
        page.mouse.move(*screen(120, 100))  # inside: move the whole box
        page.mouse.down()
        page.mouse.move(*screen(110, 90), steps=4)
        page.mouse.up()
        wait_saved(page)
        labeled = api_json(base_url, "/api/recordings/ep.mcap/annotations")["frames"]["0"]
        corners = [labeled["boxes"][0][k] for k in ("x_min", "y_min", "x_max", "y_max")]
        assert corners == pytest.approx([90, 70, 190, 160], abs=0.5)
        assert labeled["version"] == 3 and len(labeled["boxes"]) == 1
        assert errors == []


VOC = (
    "<annotation><filename>ep_000001.jpg</filename>"
    "<size><width>320</width><height>240</height><depth>3</depth></size>"
    "<object><name>{name}</name><bndbox><xmin>11</xmin><ymin>21</ymin>"
    "<xmax>60</xmax><ymax>80</ymax></bndbox></object></annotation>"
)


def test_import_and_export_from_the_page(tmp_path: Path, browser_context) -> None:
    recordings = tmp_path / "recordings"
    recordings.mkdir()
    write_episode(recordings, "ep", range(3))
    bad, good = tmp_path / "bad.xml", tmp_path / "ep_000001.xml"
    bad.write_text(VOC.format(name="&lt;b&gt;plate&lt;/b&gt;"))  # the name is <b>plate</b>
    good.write_text(VOC.format(name="bowl"))
    with labeler_server(recordings, "--no-preannotate") as (_process, base_url):
        page, errors = open_page(browser_context, base_url, "#recording=ep.mcap&frame=1")
        page.set_input_files("#voc-files", [str(bad)])
        page.wait_for_selector("#import-result li")
        items = page.locator("#import-result li").all_text_contents()
        assert items[0] == "nothing imported:"
        assert "unknown class '<b>plate</b>'" in items[1]
        assert page.locator("#import-result b").count() == 0
        page.set_input_files("#voc-files", [str(good)])
        page.wait_for_function(
            "() => document.querySelector('#import-result li')?.textContent.startsWith('imported')"
        )
        page.wait_for_function("() => window.avilLabeler.editor.current.boxes.length === 1")
        assert page.evaluate("window.avilLabeler.editor.current.boxes[0].source") == "imported"
        page.click("button[data-export=coco]")
        page.wait_for_function("() => document.querySelector('#export-result').textContent")
        result = page.text_content("#export-result")
        assert result.startswith("1 frames, 1 boxes → ")
        assert (Path(result.split(" → ")[1]) / "annotations.json").is_file()
        assert errors == []
