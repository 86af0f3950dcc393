"""The controls of the teleop page: scene conditions, episode buttons, shortcuts, status,
and the teaching controls (`collector.teleop.teach_panel`).

Every button has a keyboard shortcut (a viser command, also listed in the command palette)
and both put the same `Action` on the server's queue. The text panels are plain functions
of the session's state so they can be checked without a browser.
"""

from __future__ import annotations

import dataclasses
import enum
import html
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import viser

from collector.recording import contract
from collector.recording.catalog import RecordingListing
from collector.recording.contract import JOINT_NAMES
from collector.recording.recovery import RecoveryResult
from collector.sim.scene_config import SceneConfig
from collector.teleop.data_warnings import DataWarning, WarningThresholds, long_episode
from collector.teleop.jog import Jog, JogChange
from collector.teleop.limits import WorkspaceLimits
from collector.teleop.review import EpisodeReview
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
    TRIM_START = "review: the episode starts at the frame shown"
    TRIM_END = "review: the episode ends at the frame shown"
    TRIM_DEFAULT = "review: keep the default frames (the idle tail removed)"
    DELETE_EPISODE = "delete the episode chosen in the list (after confirmation)"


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
    review: viser.GuiFolderHandle  # shown in review only
    review_frame: viser.GuiSliderHandle  # the frame shown, 0 .. frames - 1
    review_image: viser.GuiImageHandle
    review_text: viser.GuiMarkdownHandle
    catalog: viser.GuiHtmlHandle
    delete_choice: viser.GuiDropdownHandle  # an episode of the list, or NO_EPISODE
    delete_button: viser.GuiButtonHandle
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

    def show_review(self, review: EpisodeReview | None) -> None:
        """Show the review of `review`'s episode from its first frame kept, in place of the
        live camera (one image, the review's buttons in view); hide it on None."""
        self.review.visible = review is not None
        self.camera.visible = review is None
        if review is None:
            return
        self.review_frame.max = max(review.frame_count - 1, 1)
        self.review_frame.value = review.kept.first
        self.review_image.image = review.frame_rgb(review.kept.first)


NO_EPISODE = "(no episode)"


def build_gui(
    server: viser.ViserServer,
    scene: SceneConfig,
    joint_range_rad: np.ndarray,
    camera_rgb: np.ndarray,
    limits: WorkspaceLimits,
    on_action: Callable[[Action | Jog | JogChange], None],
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
    # Above the status, for the same reason as the episode buttons; it appears at a stop.
    with gui.add_folder("Review: trim before saving", visible=False) as review:
        review_image = gui.add_image(camera_rgb, label="Episode frame", format="jpeg")
        review_frame = gui.add_slider("Frame", min=0, max=1, step=1, initial_value=0)
        for action, label in (
            (Action.TRIM_START, "Start here"),
            (Action.TRIM_END, "End here"),
            (Action.TRIM_DEFAULT, "Default trim"),
        ):
            buttons[action] = gui.add_button(label)
        review_text = gui.add_markdown("")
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
        catalog = gui.add_html("")
        delete_choice = gui.add_dropdown("Episode", (NO_EPISODE,))
        delete_button = gui.add_button("Delete episode…", color="red")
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
        review=review,
        review_frame=review_frame,
        review_image=review_image,
        review_text=review_text,
        catalog=catalog,
        delete_choice=delete_choice,
        delete_button=delete_button,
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
    *,
    score_override: float | None = None,
    waiting_for_motion: bool = False,
    warnings: tuple[DataWarning, ...] = (),
    sim_speed: float = 1.0,
) -> str:
    """The status panel: episode state, recorded time and frames, RTF (beside the slow-motion
    speed asked for, if any) and its warning, the score with the override chosen, and what
    spoils the data now."""
    shown_state = f"{state} (waiting for the spoon to move)" if waiting_for_motion else state
    lines = [
        f"**Episode:** {shown_state}",
        f"**Recorded:** {recording_s:.1f} s sim time, {frames} frames",
        f"**Real-time factor:** {real_time_factor:.2f}"
        + (f" (slow motion: {sim_speed:g}×)" if sim_speed < 1 else ""),
    ]
    if real_time_factor < 0.9 * sim_speed:
        lines.append(
            "⚠️ **Falling behind real time**: the simulation runs slower than asked; "
            "the recording stays exact in simulation time."
        )
    if auto_score is not None or score_override is not None:
        lines.append(f"**Score:** {score_text(auto_score, score_override)}")
    lines += [f"⚠️ **{warning.kind.value}**: {warning.detail}" for warning in warnings]
    if message:
        lines.append(message)
    return "\n\n".join(lines)


def score_text(auto_score: float | None, score_override: float | None) -> str:
    """`automatic 1`, `override 0.7 (automatic 1)`, or the override alone before a stop."""
    automatic = None if auto_score is None else f"automatic {auto_score:g}"
    if score_override is None:
        return automatic or "automatic"
    override = f"override {score_override:g}"
    return override if automatic is None else f"{override} ({automatic})"


def review_markdown(
    review: EpisodeReview, thresholds: WarningThresholds, score_override: float | None
) -> str:
    """What the review keeps and why to look again: the score, the frames kept against the
    episode's, and the warnings by frame."""
    kept, frames = review.kept, review.frame_count
    lines = [
        f"**Score:** {score_text(review.auto_score, score_override)}",
        f"**Keeping** frames {kept.first}-{kept.last} of 0-{frames - 1}: "
        f"{review.duration_s(kept.count):.1f} s of {review.duration_s(frames):.1f} s"
        + (" (the default: idle tail removed)" if kept == review.default else ""),
        "Move **Frame**, then **Start here** or **End here**; "
        f"at least {contract.MIN_EPISODE_FRAMES} frames are kept.",
    ]
    warnings = [f"⚠️ {warning.describe()}" for warning in review.warnings]
    length = long_episode(review.duration_s(kept.count), thresholds)
    if length is not None:
        warnings.append(f"⚠️ {length.kind.value} ({length.detail})")
    return "\n\n".join(lines + warnings)


def catalog_html(listings: list[RecordingListing]) -> str:
    """The episodes of the folder, one row each (name, condition, duration, score,
    override), then the problems of unreadable files and what recovered files lost. Names
    are escaped and wrap anywhere, so a long one is never clipped."""
    episodes = [listing for listing in listings if listing.problem is None]
    rows = [
        "<tr>"
        f"<td>{wrapping_html(listing.path.name)}</td>"
        f"<td>{html.escape(condition_text(listing))}</td>"
        f"<td>{listing.duration_s:.1f} s</td>"
        f"<td>{_listed_score(listing)}</td>"
        f"<td>{_listed_override(listing)}</td>"
        "</tr>"
        for listing in episodes
    ]
    noun = "episode" if len(episodes) == 1 else "episodes"
    parts = [f"<p><b>{len(episodes)} {noun}</b></p>"]
    if rows:
        header = "".join(
            f"<th>{name}</th>" for name in ("File", "Condition", "Duration", "Score", "Override")
        )
        parts.append(
            '<table style="width:100%;font-size:0.8em;text-align:left;table-layout:fixed">'
            f"<tr>{header}</tr>{''.join(rows)}</table>"
        )
    notes = [
        f"<li>{wrapping_html(listing.path.name)}: "
        f"{html.escape(listing.problem or listing.recovery_note or '')}</li>"
        for listing in listings
        if listing.problem or listing.recovery_note
    ]
    if notes:
        parts.append(f'<ul style="font-size:0.8em">{"".join(notes)}</ul>')
    return "".join(parts)


def condition_text(listing: RecordingListing) -> str:
    """`TG / granular / P1`."""
    return " / ".join(value or "?" for value in (listing.bowl, listing.food, listing.position))


def deletable_episodes(listings: list[RecordingListing], in_use: str | None) -> tuple[str, ...]:
    """The file names the page may delete: the folder's recordings, no partial file (one
    may be being written) and not `in_use` (the file of the episode in review)."""
    return tuple(
        listing.path.name
        for listing in listings
        if not contract.is_partial(listing.path) and listing.path.name != in_use
    )


def wrapping_html(text: str) -> str:
    """`text` as HTML that markdown also leaves as it is (markup and punctuation as
    character references), breaking anywhere when it does not fit the panel."""
    escaped = "".join(f"&#{ord(char)};" if char in _REFERENCED else char for char in text)
    return f'<span style="overflow-wrap:anywhere">{escaped}</span>'


_REFERENCED = frozenset("&<>\"'\\`*_{}[]()#+-.!|~")


def _listed_score(listing: RecordingListing) -> str:
    if listing.outcome is not None:
        return f"{listing.outcome.effective_score:g}"
    return "interrupted" if listing.end_status == contract.END_STATUS_INTERRUPTED else "unscored"


def _listed_override(listing: RecordingListing) -> str:
    if listing.outcome is None or listing.outcome.score_override is None:
        return ""
    return f"{listing.outcome.score_override:g} (automatic {listing.outcome.score:g})"


def recovery_markdown(results: list[RecoveryResult]) -> str:
    """What the start-up recovery of partial files did, one line per file."""
    return "\n\n".join(
        f"Recovered {result.frames_recovered} frames into "
        f"{wrapping_html(result.recording_path.name)}"
        if result.recording_path is not None
        else f"⚠️ {wrapping_html(f'{result.partial_path.name}: {result.problem}')}"
        for result in results
    )
