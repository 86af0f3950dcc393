"""`PageOperator`: records demonstrations through the teleop page with the keyboard only.

It does what a person at the page does, with Playwright's mouse and keyboard: it picks the
scene's conditions in the page's Scene panel, presses R, plays the planned scoop as jog-key
sequences (`collector.page_operator.plan`), setting each sequence's jog step and speed with
the page's step and speed keys, presses R again, accepts the review's default trim and saves with K.
The page queues the presses and goes through them at the jog speed; the operator presses
as a person tapping a key does, keeping a little motion queued ahead of the arm
(`OperatorConfig.lead_s`), so the arm does not stop between the steps of a leg. It sets
the step and speed with keys, which cost what a jog key costs, where working a dropdown
takes seconds of a headless page.
It reads only the page: the status line's real-time factor (to know how long the queued
steps take) and the automatic score. Where the cup starts and where the bowl is it
computes from the scene it chose, as `collector.sim` builds it.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from playwright.sync_api import Page

from collector.expert.scoop import ScoopParams
from collector.expert.scripted_expert import ScoopRanges, sample_scoop_params
from collector.page_operator.plan import KeySequence, ScoopJogs, scoop_sequences
from collector.sim.feeding_sim import FeedingSim
from collector.sim.ik import SpoonIK
from collector.sim.scene import Scene, build_scene
from collector.sim.scene_config import SceneConfig
from collector.sim.station import SimStation
from collector.teleop.gui import SHORTCUTS, Action
from collector.teleop.jog import JogChange

_HOTKEYS = {shortcut.action: shortcut.hotkey.lower() for shortcut in SHORTCUTS}
# Start, stop, save (the default trim accepted as shown): the page's own shortcuts.
EPISODE_KEYS = tuple(
    _HOTKEYS[action] for action in (Action.TOGGLE_RECORDING, Action.TOGGLE_RECORDING, Action.SAVE)
)
_RECORDED = re.compile(r"Recorded:\s*([\d.]+) s sim time, (\d+) frames")
_REAL_TIME_FACTOR = re.compile(r"Real-time factor:\s*([\d.]+)")
_SCORE = re.compile(r"Score:\s*automatic ([\d.]+)")


@dataclass(frozen=True)
class OperatorConfig:
    """How the operator presses and waits."""

    lead_s: float = 1.0  # simulated seconds of queued jog kept ahead of the arm
    settle_s: float = 0.25  # simulated seconds let pass after the last step, before the stop
    jogs: ScoopJogs = field(default_factory=ScoopJogs)
    # Each demo's scoop drawn from these ranges with the demo's seed, as the scripted expert
    # draws its own (entry and lift pitch, heights, drag line; the heading stays the
    # page's); None: the default scoop in every demo.
    scoop_ranges: ScoopRanges | None = None
    page_timeout_s: float = 120.0  # the longest wait for anything on the page


@dataclass(frozen=True)
class Conditions:
    """What the operator picks in the page's Scene panel."""

    bowl: str = "TG"
    food: str = "granular"
    position: str = "P1"
    seed: int = 0


@dataclass(frozen=True)
class PageDemo:
    """One demonstration recorded through the page."""

    path: Path
    conditions: Conditions
    actions: int  # the scoop's key sequences (each several presses of one jog key)
    episode_presses: int  # R to start, R to stop, K to save
    refused: tuple[str, ...]  # sequences after which the page showed a refused jog
    auto_score: float  # as the page showed it at the stop
    frames_at_stop: int  # recorded frames at the stop, before the trim
    wall_s: float  # from pressing R to the file in the folder


def start_pose(scene_config: SceneConfig) -> tuple[Scene, np.ndarray, np.ndarray]:
    """The scene as the page builds it for `scene_config`, and the cup-centre pose at the
    arm's start configuration (position, 3x3 rotation)."""
    scene = build_scene(scene_config)
    station = SimStation(FeedingSim(scene))
    pos_m, rot = SpoonIK().site_pose(station.joint_targets_rad)
    return scene, pos_m, rot


class PageOperator:
    """Drives the teleop page open at `url` in `page`; its episodes land in `folder`.
    `scene_base` is the server's scene config (the conditions the operator picks replace
    its names)."""

    def __init__(
        self,
        page: Page,
        url: str,
        folder: Path,
        scene_base: SceneConfig,
        config: OperatorConfig | None = None,
    ) -> None:
        self.page = page
        self.url = url
        self.folder = folder
        self.scene_base = scene_base
        self.config = config or OperatorConfig()
        self._timeout_ms = self.config.page_timeout_s * 1e3
        self._arm_done_s = 0.0  # when (perf_counter) the arm ends the steps queued so far
        self._jog_controls: dict[str, str] = {}  # what the page's jog step and speed show
        self._factor = 1.0  # the page's real-time factor, as last read

    def open(self) -> None:
        """Load the page and wait until its controls are drawn."""
        self.page.goto(self.url)
        self._start_button().wait_for(timeout=self._timeout_ms)
        self._jog_controls = {
            setting: self._labelled(label).input_value()
            for setting, label in (("step", "Jog step"), ("speed", "Jog speed"))
        }

    def record(self, conditions: Conditions) -> PageDemo:
        """Pick `conditions` on the page and record, review and save one scoop."""
        self._choose(conditions)
        scene_config = SceneConfig(
            **{
                **self.scene_base.__dict__,
                "bowl": conditions.bowl,
                "food": conditions.food,
                "position": conditions.position,
                "seed": conditions.seed,
            }
        )
        scene, pos_m, rot = start_pose(scene_config)
        plan = scoop_sequences(scene, pos_m, rot, self._scoop(conditions), self.config.jogs)
        before = set(self.folder.glob("*.mcap"))
        started_s = time.perf_counter()
        self.page.keyboard.press(EPISODE_KEYS[0])
        self._shown("waiting for the spoon to move")
        refused = []
        for sequence in plan:
            self._play(sequence)
            if self.page.get_by_text("Jog refused").count() > 0:
                refused.append(sequence.what)
        self._wait_until(self._arm_done_s + self.config.settle_s / self._factor)
        self.page.keyboard.press(EPISODE_KEYS[1])
        status = self._status_showing(_SCORE)  # the status itself: a review's text says it too
        score = _SCORE.search(status)
        recorded = _RECORDED.search(status)
        if score is None or recorded is None:
            raise RuntimeError(f"the page's status shows no score or frames: {status!r}")
        self._shown("Keeping frames")
        self.page.keyboard.press(EPISODE_KEYS[2])
        self._shown("Saved ")
        new = self._wait_for_new_file(before)
        return PageDemo(
            path=new,
            conditions=conditions,
            actions=len(plan),
            episode_presses=len(EPISODE_KEYS),
            refused=tuple(refused),
            auto_score=float(score.group(1)),
            frames_at_stop=int(recorded.group(2)),
            wall_s=time.perf_counter() - started_s,
        )

    def _choose(self, conditions: Conditions) -> None:
        for label, value in (
            ("Bowl", conditions.bowl),
            ("Food", conditions.food),
            ("Position", conditions.position),
        ):
            self._pick(label, value)
        seed = self._labelled("Seed")
        seed.fill(str(conditions.seed))
        seed.press("Enter")
        self._leave_inputs()

    def _pick(self, label: str, value: str) -> None:
        """Choose `value` in the page's dropdown labelled `label`, unless it shows it."""
        field_ = self._labelled(label)
        if field_.input_value() != value:
            field_.click(timeout=self._timeout_ms)
            self.page.get_by_role("option", name=value, exact=True).click(timeout=self._timeout_ms)
            self._leave_inputs()

    def _leave_inputs(self) -> None:
        """Click on the status text to leave the box, as a person does before a shortcut (a
        key typed into a box is the box's, not the page's)."""
        self.page.locator("p", has_text="Recorded:").first.click(timeout=self._timeout_ms)

    def _labelled(self, label: str):
        """The input of the page's control labelled `label`."""
        label_element = self.page.locator("label", has_text=re.compile(f"^{re.escape(label)}$"))
        return self.page.locator(f'[id="{label_element.first.get_attribute("for")}"]')

    def _play(self, sequence: KeySequence) -> None:
        """Set the sequence's step and speed and press its key, each press once the queued
        steps are down to `lead_s` of motion (in simulated time). The real-time factor is
        read again only where the step or speed changes: every read of the page is a
        second or more in which the queue runs down, and a factor read once at the start
        (while the page redraws the reset scene) runs the operator's clock behind the arm,
        which then stops between presses late in the demo."""
        changed = [self._set_jog("step", sequence.step.label)]
        changed.append(self._set_jog("speed", sequence.speed.label))
        if any(changed):
            self._factor = self._real_time_factor()
        key = sequence.jog.hotkey.lower()
        step_wall_s = sequence.speed.duration_s(sequence.jog, sequence.step) / self._factor
        for _ in range(sequence.presses):
            self._wait_until(self._arm_done_s - self.config.lead_s / self._factor)
            self.page.keyboard.press(key)
            self._arm_done_s = max(self._arm_done_s, time.perf_counter()) + step_wall_s

    def _set_jog(self, setting: str, label: str) -> bool:
        """Press the page's step or speed key until `setting` shows `label`; whether it
        pressed. The page goes through keys in order, so the next jog press takes them."""
        changes = [change for change in JogChange if change.setting == setting]
        labels = [choice.label for choice in changes[0].choices]
        notches = labels.index(label) - labels.index(self._jog_controls[setting])
        key = next(c for c in changes if (c.sign > 0) == (notches > 0)).hotkey.lower()
        for _ in range(abs(notches)):
            self.page.keyboard.press(key)
        self._jog_controls[setting] = label
        return notches != 0

    def _scoop(self, conditions: Conditions) -> ScoopParams | None:
        ranges = self.config.scoop_ranges
        if ranges is None:
            return None
        return sample_scoop_params(conditions.seed, ranges, hold_s=ScoopParams.hold_s)

    def _wait_until(self, perf_counter_s: float) -> None:
        wait_s = perf_counter_s - time.perf_counter()
        if wait_s > 0:
            self.page.wait_for_timeout(1e3 * wait_s)

    def _status(self) -> str:
        return self.page.locator("p", has_text="Recorded:").first.evaluate(
            "element => element.parentElement.innerText"
        )

    def _real_time_factor(self) -> float:
        """The real-time factor the page shows, within [0.01, 1]; the page's status lags the
        simulation when the browser is busy drawing, so the shown simulated time itself is
        no clock to wait on, while the factor, an average over a second, moves slowly."""
        match = _REAL_TIME_FACTOR.search(self._status())
        return 1.0 if match is None else min(1.0, max(float(match.group(1)), 0.01))

    def _status_showing(self, pattern: re.Pattern[str]) -> str:
        """The status line once it matches `pattern`."""
        deadline_s = time.monotonic() + self.config.page_timeout_s
        while pattern.search(status := self._status()) is None:
            if time.monotonic() > deadline_s:
                raise RuntimeError(
                    f"the page's status never matched {pattern.pattern!r}: {status!r}"
                )
            self.page.wait_for_timeout(100)
        return status

    def _shown(self, text: str) -> None:
        self.page.get_by_text(text).first.wait_for(timeout=self._timeout_ms)

    def _start_button(self):
        return self.page.get_by_role("button", name="Start recording [R]")

    def _wait_for_new_file(self, before: set[Path]) -> Path:
        deadline_s = time.monotonic() + self.config.page_timeout_s
        while True:
            new = sorted(set(self.folder.glob("*.mcap")) - before)
            if new:
                return new[-1]
            if time.monotonic() > deadline_s:
                raise RuntimeError(f"no new recording appeared in {self.folder}")
            time.sleep(0.1)
