"""The controls of the teleop page: scene conditions, episode buttons, shortcuts, status,
and the teaching controls (`collector.teleop.teach_panel`).

Every button has a keyboard shortcut (a viser command, also listed in the command palette)
and both put the same `Action` on the server's queue. The text panels are plain functions
of the session's state so they can be checked without a browser.
"""

from __future__ import annotations

import collections
import dataclasses
import enum
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import viser

from collector.recording.catalog import RecordingListing
from collector.recording.contract import JOINT_NAMES
from collector.recording.recovery import RecoveryResult
from collector.sim.scene_config import SceneConfig
from collector.teleop.jog import Jog
from collector.teleop.limits import WorkspaceLimits
from collector.teleop.teach_panel import TeachPanel, add_teach_panel


class Action(enum.Enum):
    TOGGLE_RECORDING = "start / stop recording"
    SAVE = "keep (save) the stopped episode"
    DISCARD = "discard the episode"
    RERECORD = "go again: discard and re-record"
    RESET = "reset the scene (new seed when randomising)"
    SCORE_AUTO = "score: automatic"
    SCORE_1 = "score override: 1"
    SCORE_07 = "score override: 0.7"
    SCORE_0 = "score override: 0"


@dataclass(frozen=True)
class Shortcut:
    action: Action
    hotkey: str  # a viser hotkey name: an upper-case letter or a digit
    key_label: str  # as shown on the page


SHORTCUTS: tuple[Shortcut, ...] = (
    Shortcut(Action.TOGGLE_RECORDING, "R", "R"),
    Shortcut(Action.SAVE, "K", "K"),
    Shortcut(Action.DISCARD, "X", "X"),
    Shortcut(Action.RERECORD, "G", "G"),
    Shortcut(Action.RESET, "N", "N"),
    Shortcut(Action.SCORE_AUTO, "U", "U"),
    Shortcut(Action.SCORE_1, "1", "1"),
    Shortcut(Action.SCORE_07, "7", "7"),
    Shortcut(Action.SCORE_0, "0", "0"),
)
"""Keys viser leaves free: W A S D Q E and the arrows move its camera, and Space or Enter
would also press the button that has focus."""
SCORE_CHOICES: dict[str, float | None] = {"auto": None, "1": 1.0, "0.7": 0.7, "0": 0.0}
SCORE_OF_ACTION: dict[Action, str] = {
    Action.SCORE_AUTO: "auto",
    Action.SCORE_1: "1",
    Action.SCORE_07: "0.7",
    Action.SCORE_0: "0",
}


@dataclass
class TeleopGui:
    """Handles of the page's controls."""

    bowl: viser.GuiDropdownHandle
    food: viser.GuiDropdownHandle
    position: viser.GuiDropdownHandle
    distractors: viser.GuiCheckboxHandle
    distractor_set: viser.GuiDropdownHandle
    seed: viser.GuiNumberHandle
    randomise: viser.GuiCheckboxHandle
    toggle_button: viser.GuiButtonHandle
    score: viser.GuiDropdownHandle
    status: viser.GuiMarkdownHandle
    camera: viser.GuiImageHandle
    joints: list[viser.GuiSliderHandle]
    catalog: viser.GuiMarkdownHandle
    teach: TeachPanel

    def scene_config(self, base: SceneConfig) -> SceneConfig:
        """`base` with the conditions chosen on the page; the names are entries of
        `base.conditions`, the set the dropdowns list."""
        return dataclasses.replace(
            base,
            bowl=self.bowl.value,
            food=self.food.value,
            position=self.position.value,
            distractors=self.distractors.value,
            distractor_set=self.distractor_set.value,
            seed=int(self.seed.value),
        )

    @property
    def score_override(self) -> float | None:
        return SCORE_CHOICES[self.score.value]


def build_gui(
    server: viser.ViserServer,
    scene: SceneConfig,
    joint_range_rad: np.ndarray,
    camera_rgb: np.ndarray,
    limits: WorkspaceLimits,
    on_action: Callable[[Action | Jog], None],
) -> TeleopGui:
    """Add the controls to `server`'s page; every button and key calls `on_action`. The
    scene dropdowns list the names of `scene.conditions`; `limits` bound the tilt."""
    gui = server.gui
    buttons: dict[Action, viser.GuiButtonHandle] = {}
    camera = gui.add_image(camera_rgb, label="Recorded camera", format="jpeg")
    with gui.add_folder("Episode"):
        for action, label in (
            (Action.TOGGLE_RECORDING, "Start recording"),
            (Action.SAVE, "Save"),
            (Action.DISCARD, "Discard"),
            (Action.RERECORD, "Re-record"),
        ):
            buttons[action] = gui.add_button(f"{label} [{key_label(action)}]")
        score_keys = "/".join(key_label(action) for action in SCORE_OF_ACTION)
        score = gui.add_dropdown(
            f"Score [{score_keys}]", tuple(SCORE_CHOICES), initial_value="auto"
        )
    # Below the episode buttons: the status gains and loses lines (the real-time warning, a
    # message), and above them it moved Stop under the pointer while Discard took its place.
    status = gui.add_markdown("")
    teach = add_teach_panel(gui, limits, on_action)
    conditions = scene.conditions
    with gui.add_folder("Scene"):
        bowl = gui.add_dropdown("Bowl", tuple(conditions.bowls), initial_value=scene.bowl)
        food = gui.add_dropdown("Food", tuple(conditions.foods), initial_value=scene.food)
        position = gui.add_dropdown(
            "Position", tuple(conditions.positions_m), initial_value=scene.position
        )
        distractors = gui.add_checkbox("Distractors", scene.distractors)
        distractor_set = gui.add_dropdown(
            "Distractor set",
            tuple(conditions.distractor_sets),
            initial_value=scene.distractor_set,
        )
        seed = gui.add_number("Seed", scene.seed, min=0, step=1)
        randomise = gui.add_checkbox("Randomise seed on reset", False)
        buttons[Action.RESET] = gui.add_button(f"Reset scene [{key_label(Action.RESET)}]")
    with gui.add_folder("Joints (fine adjustment)", expand_by_default=False):
        joints = [
            gui.add_slider(
                f"{name} (rad)", min=float(low), max=float(high), step=0.001, initial_value=0.0
            )
            for name, (low, high) in zip(JOINT_NAMES, joint_range_rad, strict=True)
        ]
    with gui.add_folder("Keyboard shortcuts"):
        gui.add_markdown(shortcuts_markdown())
    with gui.add_folder("Recordings in this folder"):
        catalog = gui.add_markdown("")
    for action, button in buttons.items():
        button.on_click(lambda _event, action=action: on_action(action))
    for shortcut in SHORTCUTS:
        command = gui.add_command(shortcut.action.value, hotkey=shortcut.hotkey)
        command.on_trigger(lambda _event, action=shortcut.action: on_action(action))
    return TeleopGui(
        bowl=bowl,
        food=food,
        position=position,
        distractors=distractors,
        distractor_set=distractor_set,
        seed=seed,
        randomise=randomise,
        toggle_button=buttons[Action.TOGGLE_RECORDING],
        score=score,
        status=status,
        camera=camera,
        joints=joints,
        catalog=catalog,
        teach=teach,
    )


def key_label(action: Action) -> str:
    """The key that triggers `action`, as the page shows it."""
    return next(shortcut.key_label for shortcut in SHORTCUTS if shortcut.action is action)


def shortcuts_markdown() -> str:
    rows = [f"| {shortcut.key_label} | {shortcut.action.value} |" for shortcut in SHORTCUTS]
    return "\n".join(["| Key | Action |", "|---|---|", *rows])


def status_markdown(
    state: str,
    recording_s: float,
    frames: int,
    real_time_factor: float,
    auto_score: float | None,
    message: str,
) -> str:
    """The status panel: episode state, recorded time and frames, RTF and its warning."""
    lines = [
        f"**Episode:** {state}",
        f"**Recorded:** {recording_s:.1f} s sim time, {frames} frames",
        f"**Real-time factor:** {real_time_factor:.2f}",
    ]
    if real_time_factor < 0.9:
        lines.append(
            "⚠️ **Falling behind real time**: the simulation runs slower than the clock; "
            "the recording stays exact in simulation time."
        )
    if auto_score is not None:
        lines.append(f"**Automatic score:** {auto_score:g}")
    if message:
        lines.append(message)
    return "\n\n".join(lines)


def catalog_markdown(listings: list[RecordingListing]) -> str:
    """Episode counts per condition, the problems of unreadable files and what recovered
    files lost."""
    counts = collections.Counter(
        (listing.bowl, listing.food, listing.position)
        for listing in listings
        if listing.problem is None
    )
    rows = [
        f"| {bowl} | {food} | {position} | {count} |"
        for (bowl, food, position), count in sorted(counts.items())
    ]
    problems = [
        f"- {listing.path.name}: {listing.problem or listing.recovery_note}"
        for listing in listings
        if listing.problem or listing.recovery_note
    ]
    total = sum(counts.values())
    parts = [f"**{total} episodes**"]
    if rows:
        parts.append(
            "\n".join(["| Bowl | Food | Position | Episodes |", "|---|---|---|---|", *rows])
        )
    if problems:
        parts.append("\n".join(problems))
    return "\n\n".join(parts)


def recovery_markdown(results: list[RecoveryResult]) -> str:
    """What the start-up recovery of partial files did, one line per file."""
    return "\n\n".join(
        f"Recovered {result.frames_recovered} frames into {result.recording_path.name}"
        if result.recording_path is not None
        else f"⚠️ {result.partial_path.name}: {result.problem}"
        for result in results
    )
