"""The page's teaching controls: the handles' legend, the view lock, the tilt, the jog keys.

Each jog key is a viser command with a hotkey, like the episode shortcuts: pressing it puts
its `Jog` (or, for the step and speed keys, its `JogChange`) on the server's queue. The
legend and the key list are plain functions of the handle colours and the `Jog` and
`JogChange` tables, so the page always says what the handles and keys do.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import viser

from collector.sim.cup_frame import cup_angles
from collector.teleop.handles import AXIS_COLORS
from collector.teleop.jog import (
    DEFAULT_JOG_SPEED,
    DEFAULT_JOG_STEP,
    JOG_SPEEDS,
    JOG_STEPS,
    Jog,
    JogAxis,
    JogChange,
    JogSpeed,
    JogStep,
)
from collector.teleop.limits import WorkspaceLimits

LOCK_VIEW_LABEL = "Lock view"
TURN_LABEL = "Allow turning (yaw)"
ROLL_LABEL = "Unlock roll"
TILT_LABEL = "Tilt (° tip down)"
_JOG_PAIRS = (
    (Jog.AWAY, Jog.TOWARDS),
    (Jog.LEFT, Jog.RIGHT),
    (Jog.UP, Jog.DOWN),
    (Jog.TIP_DOWN, Jog.TIP_UP),
    (Jog.TURN_LEFT, Jog.TURN_RIGHT),
    (Jog.ROLL_POSITIVE, Jog.ROLL_NEGATIVE),
)
_CHANGE_PAIRS = (
    (JogChange.LARGER_STEP, JogChange.SMALLER_STEP),
    (JogChange.FASTER, JogChange.SLOWER),
)
_NEEDS = {JogAxis.HEADING: TURN_LABEL, JogAxis.ROLL: ROLL_LABEL}


@dataclass
class TeachPanel:
    """Handles of the teaching controls."""

    notice: viser.GuiMarkdownHandle  # one line: a refused jog, why the arm holds, the queue
    lock_view: viser.GuiCheckboxHandle
    tilt_deg: viser.GuiSliderHandle
    jog_step: viser.GuiDropdownHandle
    jog_speed: viser.GuiDropdownHandle
    allow_turn: viser.GuiCheckboxHandle
    unlock_roll: viser.GuiCheckboxHandle

    @property
    def step(self) -> JogStep:
        return next(step for step in JOG_STEPS if step.label == self.jog_step.value)

    @property
    def speed(self) -> JogSpeed:
        return next(speed for speed in JOG_SPEEDS if speed.label == self.jog_speed.value)

    def show(self, hold_reason: str | None, jog_refusal: str, queued_steps: int) -> None:
        """The notice: why the arm holds, else the last refused jog, else the jog steps still
        queued, else nothing; only a change goes to the page."""
        notice = f"⚠️ Held at the nearest reachable pose: {hold_reason}" if hold_reason else ""
        notice = notice or (f"⚠️ {jog_refusal}" if jog_refusal else "")
        if not notice and queued_steps:
            notice = f"Jogging: {queued_steps} more step{'s' if queued_steps > 1 else ''} queued"
        if self.notice.content != notice:
            self.notice.content = notice

    def tilt_shown_deg(self, goal_rot: np.ndarray) -> int:
        """The tilt slider's value for the spoon orientation `goal_rot`: its pitch in whole
        degrees, clipped to the slider's range."""
        pitch_deg = float(np.rad2deg(cup_angles(goal_rot).pitch_rad))
        return round(float(np.clip(pitch_deg, self.tilt_deg.min, self.tilt_deg.max)))

    def change(self, change: JogChange) -> str | None:
        """Move the jog step or speed one notch (the dropdown shows it); None, or why it
        stays (already the largest or smallest)."""
        dropdown = self.jog_step if change.setting == "step" else self.jog_speed
        labels = [choice.label for choice in change.choices]
        index = labels.index(dropdown.value) + change.sign
        if not 0 <= index < len(labels):
            end = "largest" if change.sign > 0 else "smallest"
            return f"Jog {change.setting} stays at {dropdown.value}, the {end}"
        dropdown.value = labels[index]
        return None

    def jog_refusal(self, jog: Jog) -> str | None:
        """Why `jog` is off (its axis not enabled on the page), or None."""
        if jog.axis is JogAxis.HEADING and not self.allow_turn.value:
            return f"turning is off: tick “{TURN_LABEL}”"
        if jog.axis is JogAxis.ROLL and not self.unlock_roll.value:
            return f"roll is locked: tick “{ROLL_LABEL}”"
        return None


def add_teach_panel(
    gui: viser.GuiApi, limits: WorkspaceLimits, on_jog: Callable[[Jog | JogChange], None]
) -> TeachPanel:
    """Add the teaching controls to the page; every jog key (and step or speed key) calls
    `on_jog`."""
    with gui.add_folder("Teach: handles and keys"):
        notice = gui.add_markdown("")
        gui.add_markdown(legend_markdown())
        lock_view = gui.add_checkbox(
            LOCK_VIEW_LABEL, True, hint="Keep the camera still: drags off the handles do nothing"
        )
        tilt_deg = gui.add_slider(
            TILT_LABEL,
            min=round(float(np.rad2deg(limits.min_pitch_rad))),
            max=round(float(np.rad2deg(limits.max_pitch_rad))),
            step=1,
            initial_value=0,
        )
        jog_step = gui.add_dropdown(
            "Jog step",
            tuple(step.label for step in JOG_STEPS),
            initial_value=DEFAULT_JOG_STEP.label,
            hint="How far one press of a jog key moves the cup (along the table / in tilt)",
        )
        jog_speed = gui.add_dropdown(
            "Jog speed",
            tuple(speed.label for speed in JOG_SPEEDS),
            initial_value=DEFAULT_JOG_SPEED.label,
            hint="How fast the arm goes through the queued jog steps, without stopping between",
        )
        allow_turn = gui.add_checkbox(TURN_LABEL, False)
        unlock_roll = gui.add_checkbox(ROLL_LABEL, False)
        gui.add_markdown(jog_keys_markdown())
    for jog in (*Jog, *JogChange):
        command = gui.add_command(f"jog {jog.label}", hotkey=jog.hotkey)
        command.on_trigger(lambda _event, jog=jog: on_jog(jog))
    return TeachPanel(notice, lock_view, tilt_deg, jog_step, jog_speed, allow_turn, unlock_roll)


def legend_markdown() -> str:
    """Which handle moves the cup where, in the handles' own colours."""
    red, green, blue = (
        f'<span style="color:{color}">■ {name}</span>'
        for color, name in zip(AXIS_COLORS, ("red", "green", "blue"), strict=True)
    )
    rows = [
        f"| {red} arrow | to the robot's right (+x); drag back: its left |",
        f"| {green} arrow | away from the robot (+y); drag back: towards it |",
        f"| {blue} arrow | up (+z); drag back: down |",
        f"| {red} arc | tilt: the tip down or up (the scoop's pitch) |",
        f"| {blue} arc | turn about the vertical (with “{TURN_LABEL}”) |",
        f"| {green} arc | roll about the cup's long axis (with “{ROLL_LABEL}”) |",
    ]
    return "\n".join(
        [
            "The handles sit above the cup; arrows move it along the table, not the cup's tilt.",
            "",
            "| Handle | Moves the cup |",
            "|---|---|",
            *rows,
        ]
    )


def jog_keys_markdown() -> str:
    """The jog keys, two to a row: each press queues one jog step; then the keys that move
    the step and speed dropdowns one notch."""
    rows = []
    for first, second in _JOG_PAIRS:
        needs = f" (with “{_NEEDS[first.axis]}”)" if first.axis in _NEEDS else ""
        rows.append(f"| {first.hotkey} / {second.hotkey} | {first.label} / {second.label}{needs} |")
    for larger, smaller in _CHANGE_PAIRS:
        rows.append(f"| {larger.hotkey} / {smaller.hotkey} | {larger.label} / {smaller.label} |")
    return "\n".join(
        [
            "Each jog press queues one step; the arm goes through them at the jog speed.",
            "",
            "| Key | One press |",
            "|---|---|",
            *rows,
        ]
    )
