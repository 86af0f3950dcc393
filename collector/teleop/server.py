"""`TeleopServer`: the browser teleop page (viser) around a `TeleopSession`.

Threads: viser calls the GUI and handle callbacks on its own threads; they only queue an
`Action`, a `Jog` or a `JogChange`, or store the latest handle pose or slider edit (the
sliders the server also moves are `FollowedInputs`, so no edit is lost). One simulation thread
owns the session: each 60 Hz tick it applies the queued actions and the newest handle pose,
steps the physics (recording when asked), sends the body and food poses to the page at
`view_hz`, and the camera image and status at lower rates, then waits for the wall clock
when it is ahead.

Every HTTP request and WebSocket upgrade first meets the server's `AccessPolicy`
(`collector.teleop.access`, hooked into viser by `collector.teleop.viser_guard`): other
sites' pages in the operator's browser cannot load the page's stream or press its buttons.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import viser

from collector.recording.catalog import delete_recording, list_recordings
from collector.recording.recovery import RecoveryResult, recover_folder
from collector.sim.camera_worker import CameraWorker
from collector.sim.cup_frame import with_pitch
from collector.sim.scene_config import SceneConfig
from collector.teleop.access import AccessPolicy, check_token, page_url
from collector.teleop.followed_inputs import FollowedInputs
from collector.teleop.gui import (
    NO_EPISODE,
    SCORE_OF_ACTION,
    Action,
    TeleopGui,
    build_gui,
    catalog_html,
    deletable_episodes,
    key_label,
    recovery_markdown,
    review_markdown,
    status_markdown,
    wrapping_html,
)
from collector.teleop.handles import HandlesConfig, TeachHandles
from collector.teleop.jog import MAX_JOG_LEAD_S, Jog, JogChange, jogged_pose
from collector.teleop.latency import LatencyLog
from collector.teleop.realtime_pacer import RealTimePacer
from collector.teleop.session import EpisodeState, SessionConfig, TeleopSession
from collector.teleop.view import SceneView, ViewDetail
from collector.teleop.view_lock import ViewLock
from collector.teleop.viser_guard import RequestGuard, start_guarded_viser

LOOPBACK_HOST = "127.0.0.1"


@dataclass(frozen=True)
class TeleopServerConfig:
    """The page's server and its update rates."""

    session: SessionConfig = field(default_factory=SessionConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)
    host: str = LOOPBACK_HOST  # the address bound; off loopback, give a token
    port: int = 8080  # 0: any free port
    public_hosts: tuple[str, ...] = ()  # names remote browsers use, beside the bound address
    token: str | None = None  # every request must carry it when set
    view_hz: float = 30.0  # body and food poses sent to the page
    view_detail: ViewDetail = field(default_factory=ViewDetail)  # how finely the page draws
    camera_view_hz: float = 5.0  # the camera image shown beside the 3D view
    status_hz: float = 4.0
    # Simulated seconds per wall second: below 1 the arm, the food and the recording clock
    # slow down alike, for careful teaching or a computer whose browser lags; the recording
    # stays exact at 30 Hz of simulated time.
    sim_speed: float = 1.0
    handles: HandlesConfig = field(default_factory=HandlesConfig)
    view_from_m: tuple[float, float, float] = (0.55, 1.05, 0.60)  # the page's first viewpoint
    view_at_m: tuple[float, float, float] = (-0.05, 0.42, 0.18)

    def __post_init__(self) -> None:
        if self.token is not None:
            check_token(self.token)
        if not 0 < self.sim_speed <= 1:
            raise ValueError(f"--sim-speed must be in (0, 1]; got {self.sim_speed:g}")


class TeleopServer:
    """Serves the page and runs the simulation thread; `start()`, then `close()`."""

    def __init__(self, config: TeleopServerConfig) -> None:
        self.config = config
        config.session.folder.mkdir(parents=True, exist_ok=True)
        self.recovered: list[RecoveryResult] = recover_folder(config.session.folder)
        self.session = TeleopSession(config.session, config.scene)
        self.latency = LatencyLog()
        self.guard = RequestGuard()
        self.server = start_guarded_viser(config.host, config.port, self.guard)
        self.server.scene.set_up_direction("+z")
        # No mesh casts a shadow (`SceneView`): the lights' shadow pass would draw for nothing.
        self.server.scene.configure_default_lights(cast_shadow=False)
        if not config.view_detail.environment_map:
            # A hemisphere light gives the fill that image-based lighting gives, for little.
            self.server.scene.configure_environment_map(None)
            self.server.scene.add_light_hemisphere(
                "/fill_light", sky_color=(255, 255, 255), ground_color=(150, 140, 130)
            )
        self.server.initial_camera.position = config.view_from_m
        self.server.initial_camera.look_at = config.view_at_m
        self._actions: queue.Queue[Action | Jog | JogChange] = queue.Queue()
        self._delete_lock = threading.Lock()
        self._jog_notice = ""
        self._snap_requested = threading.Event()
        self._delete_name: str | None = None  # confirmed on the page, for the sim thread
        self._review_frame_shown: int | None = None
        self._message = recovery_markdown(self.recovered)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="teleop-sim", daemon=True)
        self.pacer = self._new_pacer()
        self._draw_scene()
        joint_range = self.session.ik.model.jnt_range[:6]
        self.gui: TeleopGui = build_gui(
            self.server,
            config.scene,
            joint_range,
            self._blank_image(),
            self.session.controller.limits,
            self.request,
        )
        self._joint_inputs = FollowedInputs(self.server, self.gui.joints)
        self.gui.delete_button.on_click(self._on_delete_click)
        teach = self.gui.teach
        self._view_lock = ViewLock(
            self.server, teach.lock_view.value, (config.view_from_m, config.view_at_m)
        )
        teach.lock_view.on_update(lambda _event: self._view_lock.set_locked(teach.lock_view.value))
        teach.allow_turn.on_update(lambda _event: self._show_rings())
        teach.unlock_roll.on_update(lambda _event: self._show_rings())
        self._tilt_input = FollowedInputs(self.server, (teach.tilt_deg,))
        self._show_rings()
        self._sync_joint_sliders()
        self._refresh_catalog()
        self.guard.policy = AccessPolicy.for_server(
            config.host, self.server.get_port(), config.public_hosts, config.token
        )

    @property
    def url(self) -> str:
        """The page's address, with the token when there is one."""
        config = self.config
        return page_url(config.host, self.server.get_port(), config.public_hosts, config.token)

    def start(self) -> None:
        self._thread.start()

    def request(self, action: Action | Jog | JogChange) -> None:
        """Queue an action, a jog or a step or speed change for the simulation thread, as a
        button or key does."""
        self._actions.put(action)

    def request_delete(self, name: str) -> None:
        """Queue the deletion of the folder's recording `name` (a file name of the list), as
        the confirmation on the page does; any other name is refused there."""
        with self._delete_lock:
            self._delete_name = name
        self.request(Action.DELETE_EPISODE)

    def close(self) -> None:
        """Stop the simulation thread, discard an unsaved episode, stop the server."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        self.session.close()
        self._camera.close()
        self.server.stop()

    def _draw_scene(self) -> None:
        session = self.session
        self._view = SceneView(
            self.server, session.scene, session.station.sim.data, self.config.view_detail
        )
        self._camera = CameraWorker(session.scene, max_pending=1)
        self._handles = TeachHandles(
            self.server, self.config.handles, on_release=self._snap_requested.set
        )
        self._handles.place(*session.controller.goal_pose)

    def _redraw_scene(self) -> None:
        self._view.remove()
        self._camera.close()
        self._handles.remove()
        self._draw_scene()
        self._show_rings()

    def _show_rings(self) -> None:
        teach = self.gui.teach
        self._handles.show_rings(teach.allow_turn.value, teach.unlock_roll.value)

    def _on_delete_click(self, event: viser.GuiEvent) -> None:
        """Ask the person who clicked, in a modal, before deleting the chosen episode."""
        name = self.gui.delete_choice.value
        if event.client is None or name == NO_EPISODE:
            return
        with event.client.gui.add_modal("Delete this episode?") as modal:
            event.client.gui.add_markdown(
                f"{wrapping_html(name)} is deleted from the recordings folder; this cannot be "
                "undone."
            )
            confirm = event.client.gui.add_button("Delete", color="red")
            cancel = event.client.gui.add_button("Cancel")

        def confirmed(_event: viser.GuiEvent) -> None:
            modal.close()
            self.request_delete(name)

        confirm.on_click(confirmed)
        cancel.on_click(lambda _event: modal.close())

    def _run(self) -> None:
        session = self.session
        rate_hz = session.scene.config.control_rate_hz
        ticks_per_view = max(1, round(rate_hz / self.config.view_hz))
        ticks_per_image = max(1, round(rate_hz / self.config.camera_view_hz))
        ticks_per_status = max(1, round(rate_hz / self.config.status_hz))
        tick = 0
        pending_latency: list[tuple[float, float]] = []
        while not self._stop.is_set():
            started_s = time.perf_counter()
            self._apply_actions()
            received_s = self._apply_goals()
            session.tick()
            if received_s is not None:
                pending_latency.append((received_s, time.perf_counter()))
            if tick % ticks_per_view == 0:
                self._view.update(session.station.sim.data)
                if session.controller.joint_goal_active or self._snap_requested.is_set():
                    self._snap_requested.clear()
                    self._snap_gizmo()
                sent_s = time.perf_counter()
                for received, applied in pending_latency:
                    self.latency.add(applied - received, sent_s - received)
                pending_latency.clear()
            if tick % ticks_per_image == 0:
                self._update_camera()
            self._update_review_image()
            if tick % ticks_per_status == 0:
                self._update_status()
                self._update_teach_panel()
            self.latency.add_tick(time.perf_counter() - started_s)
            tick += 1
            self.pacer.wait()

    def _apply_goals(self) -> float | None:
        """Hand the newest handle or slider goal to the controller; the handle report's
        receive time, if new."""
        drag = self._handles.take_drag()
        joints_rad = self._joint_inputs.take_edit()
        tilt_edit_deg = self._tilt_input.take_edit()
        controller = self.session.controller
        if joints_rad is not None:
            controller.set_joint_goal(np.array(joints_rad))
        if tilt_edit_deg is not None:
            pos_m, rot = controller.goal_pose
            controller.set_goal_pose(pos_m, with_pitch(rot, float(np.deg2rad(tilt_edit_deg[0]))))
            self._snap_requested.set()
        if drag is None:
            return None
        controller.set_goal_pose(*self._handles.goal_from(drag, controller.limits))
        if drag.released:
            self._jog_notice = ""
        return drag.received_s

    def _apply_actions(self) -> None:
        while True:
            try:
                action = self._actions.get_nowait()
            except queue.Empty:
                return
            try:
                self._apply(action)
            except (RuntimeError, ValueError, OSError) as error:
                self._message = f"⚠️ {wrapping_html(str(error))}"
            self._update_status()  # every action shows at once, not at the next status tick

    def _apply(self, action: Action | Jog | JogChange) -> None:
        session, gui = self.session, self.gui
        if isinstance(action, Jog):
            self._jog(action)
            return
        if isinstance(action, JogChange):
            refusal = gui.teach.change(action)
            self._jog_notice = "" if refusal is None else f"Key refused ({action.label}): {refusal}"
            self._update_teach_panel()
            return
        if action in SCORE_OF_ACTION:
            gui.score.value = SCORE_OF_ACTION[action]
            self._update_review_text()
            return
        if action is Action.TOGGLE_RECORDING:
            if session.state is EpisodeState.RECORDING:
                score = session.stop()
                self._message = (
                    f"Stopped: automatic score {score:g}. Trim it below, then save "
                    f"[{key_label(Action.SAVE)}] or discard [{key_label(Action.DISCARD)}]."
                )
                gui.toggle_button.label = f"Start recording [{key_label(Action.TOGGLE_RECORDING)}]"
                self._show_review()
                return
            if session.state is EpisodeState.REVIEW:
                raise RuntimeError(
                    f"save [{key_label(Action.SAVE)}] or discard [{key_label(Action.DISCARD)}] "
                    "the stopped episode first"
                )
            self._show_pending("starting: resetting the scene")
            self._restart(session.start)
            gui.toggle_button.label = f"Stop recording [{key_label(Action.TOGGLE_RECORDING)}]"
            self._message = "Recording: the episode starts when the spoon first moves."
        elif action is Action.SAVE:
            override = gui.score_override
            self._show_pending("saving")
            path = session.save(override)
            gui.score.value = "auto"
            scored = "" if override is None else f", override {override:g}"
            self._message = (
                f"Saved {wrapping_html(path.name)} (score {session.last_auto_score:g}{scored})"
            )
            self._show_review()
            self._refresh_catalog()
        elif action is Action.DISCARD:
            session.discard()
            gui.toggle_button.label = f"Start recording [{key_label(Action.TOGGLE_RECORDING)}]"
            self._message = "Discarded."
            self._show_review()
        elif action is Action.RERECORD:
            self._show_pending("starting again: resetting the scene")
            self._restart(session.rerecord)
            gui.toggle_button.label = f"Stop recording [{key_label(Action.TOGGLE_RECORDING)}]"
            self._message = "Recording again."
            self._show_review()
        elif action is Action.RESET:
            if gui.randomise.value and session.state is EpisodeState.IDLE:
                gui.seed.value = int(np.random.default_rng().integers(0, 1_000_000))
            self._show_pending("resetting the scene")
            self._restart(session.reset)
            self._message = "Scene reset."
        elif action in (Action.TRIM_START, Action.TRIM_END, Action.TRIM_DEFAULT):
            self._trim(action)
        elif action is Action.DELETE_EPISODE:
            self._delete_chosen()

    def _trim(self, action: Action) -> None:
        review = self.session.review
        if review is None:
            raise RuntimeError("no stopped episode to trim")
        frame = int(self.gui.review_frame.value)
        if action is Action.TRIM_START:
            review.keep(frame, review.kept.last)
        elif action is Action.TRIM_END:
            review.keep(review.kept.first, frame)
        else:
            review.keep(review.default.first, review.default.last)
        self._message = ""
        self._update_review_text()

    def _delete_chosen(self) -> None:
        """Delete the recording confirmed on the page: only a name the folder's list offers
        for deletion, so never a file outside the folder, a partial file or the one under
        review."""
        with self._delete_lock:
            name, self._delete_name = self._delete_name, None
        folder = self.config.session.folder
        in_review = self.session.recording_path
        offered = deletable_episodes(
            list_recordings(folder), None if in_review is None else in_review.name
        )
        if name is None or name not in offered:
            raise ValueError(f"{name}: not a recording of {folder} that can be deleted")
        delete_recording(folder / name)
        self._message = f"Deleted {wrapping_html(name)}."
        self._refresh_catalog()

    def _show_pending(self, doing: str) -> None:
        """Show what a slow action is doing before it runs (a scene reset takes a while)."""
        self._message = f"⏳ {doing}…"
        self._update_status()

    def _show_review(self) -> None:
        """Show the review panel of the stopped episode, or hide it when there is none."""
        review = self.session.review
        self.gui.show_review(review)
        self._review_frame_shown = None if review is None else review.kept.first
        self._update_review_text()

    def _update_review_text(self) -> None:
        review = self.session.review
        if review is None:
            return
        text = review_markdown(review, self.config.session.warnings, self.gui.score_override)
        if text != self.gui.review_text.content:  # the score dropdown may have changed
            self.gui.review_text.content = text

    def _update_review_image(self) -> None:
        """Show the frame the review's slider is on, once per change."""
        review = self.session.review
        if review is None:
            return
        frame = int(self.gui.review_frame.value)
        if frame != self._review_frame_shown:
            self.gui.review_image.image = review.frame_rgb(frame)
            self._review_frame_shown = frame

    def _new_pacer(self) -> RealTimePacer:
        """A pacer for the station's control rate at the configured speed."""
        return RealTimePacer(1.0 / self.session.station.control_hz, self.config.sim_speed)

    def _restart(self, begin: Callable[[SceneConfig], object]) -> None:
        """Run `begin(scene_config)` (a reset or a start) and redraw if the scene changed."""
        scene_before = self.session.scene
        begin(self.gui.scene_config(self.session.scene_config))
        if self.session.scene is not scene_before:
            self._redraw_scene()
            self.pacer = self._new_pacer()
        self._snap_gizmo()
        self._sync_joint_sliders()

    def _jog(self, jog: Jog) -> None:
        """Queue one jog step after the queued ones, or refuse, with a one-line notice, a step
        past a limit or a press while the arm is already over `MAX_JOG_LEAD_S` behind."""
        teach, controller = self.gui.teach, self.session.controller
        pos_m, rot = jogged_pose(jog, teach.step, *controller.queued_pose)
        refusal = teach.jog_refusal(jog) or controller.limit_broken(pos_m, rot)
        if refusal is None and controller.queued_s > MAX_JOG_LEAD_S:
            refusal = f"the arm is over {MAX_JOG_LEAD_S:g} s of steps behind the keys: wait for it"
        if refusal is None:
            speed = teach.speed
            controller.queue_goal_pose(pos_m, rot, speed.speed_m_s, speed.angular_speed_rad_s)
            self._snap_gizmo()
        self._jog_notice = "" if refusal is None else f"Jog refused ({jog.label}): {refusal}"
        self._update_teach_panel()

    def _snap_gizmo(self) -> None:
        """Put the handles where the arm is going (the last queued jog step, else the clamped
        goal), after a release, a jog or a reset."""
        self._handles.place(*self.session.controller.queued_pose)

    def _update_teach_panel(self) -> None:
        controller = self.session.controller
        teach = self.gui.teach
        teach.show(controller.hold_reason, self._jog_notice, controller.queued_steps)
        self._tilt_input.show((teach.tilt_shown_deg(controller.queued_pose[1]),))

    def _sync_joint_sliders(self) -> None:
        self._joint_inputs.show([float(q) for q in self.session.station.joint_targets_rad])

    def _update_camera(self) -> None:
        """Show the camera: while recording, the recorder's own newest frame (no second
        render); in review nothing (the review's frame takes its place); otherwise a frame
        rendered for the view."""
        if self.session.review is not None:
            return
        recorded = self.session.recorded_frame_rgb
        if recorded is not None:
            self.gui.camera.image = recorded
            return
        frames = self._camera.ready()
        if frames:
            self.gui.camera.image = frames[-1].rgb
        self._camera.submit(0, self.session.station.sim.data)

    def _update_status(self) -> None:
        session = self.session
        self.gui.status.content = status_markdown(
            session.state.value,
            session.recording_s,
            session.frames_written,
            self.pacer.real_time_factor,
            session.auto_score,
            self._message,
            score_override=self.gui.score_override,
            waiting_for_motion=session.waiting_for_motion,
            warnings=tuple(session.active_warnings),
            sim_speed=self.config.sim_speed,
        )
        self._update_review_text()
        if not session.controller.joint_goal_active:  # leave the sliders to the operator
            self._sync_joint_sliders()

    def _refresh_catalog(self) -> None:
        listings = list_recordings(self.config.session.folder)
        self.gui.catalog.content = catalog_html(listings)
        in_review = self.session.recording_path
        names = deletable_episodes(listings, None if in_review is None else in_review.name)
        choice = self.gui.delete_choice
        choice.options = names or (NO_EPISODE,)
        if choice.value not in choice.options:
            choice.value = choice.options[0]

    def _blank_image(self) -> np.ndarray:
        camera = self.session.scene.config.camera
        return np.zeros((camera.height_px, camera.width_px, 3), dtype=np.uint8)
