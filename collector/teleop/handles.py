"""`TeachHandles`: the grab handles on the page that set the cup's goal pose.

They are viser transform controls (drei's `PivotControls`) drawn at a fixed size on screen,
however far the camera is, with wide lines: an arrow's grab target is a cylinder about 4.5
line widths across, a ring's a band 4 line widths wide. None of them covers the spoon or the
cup: the arrows sit at a handle point a fixed offset above the cup, the rings' arcs run
around it at a distance.

- Move: three arrows at the handle point along the table axes (not the cup's tilted frame):
  red +x the robot's right, green +y away from the robot, blue +z up. No planes, no rings.
- Tilt: a red arc around the cup, below it on the robot's side, turning it about the lateral
  axis (horizontal, across the cup): the scoop's pitch, and nothing else.
- Turn (yaw, when enabled): a blue arc at the handle point, about the vertical.
- Roll (when unlocked): a green arc around the cup, about its long axis.

A drag on a ring turns the cup by the angle the ring turned since it was placed, about the
ring's axis; the server places the handles again at every release, on the goal the
controller kept.
"""

from __future__ import annotations

import enum
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import viser

from collector.sim.cup_frame import CupAngles, cup_angles, cup_rotation, turned
from collector.teleop.limits import (
    WorkspaceLimits,
    clamp_angles,
    quat_to_rotation,
    rotation_to_quat,
)

AXIS_COLORS = ("#ff2060", "#20df80", "#2080ff")
"""drei `PivotControls`' colours of the x, y and z handles (viser sets no others)."""


@dataclass(frozen=True)
class HandlesConfig:
    """How the handles look, and where they sit."""

    size_px: float = 120.0  # arrow length on screen; the rings' radius is 0.65 of it
    line_width_px: float = 6.0
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.10)  # handle point from the cup centre
    opacity: float = 0.9


class Handle(enum.Enum):
    MOVE = "move"
    TILT = "tilt"
    TURN = "turn"
    ROLL = "roll"


@dataclass(frozen=True)
class HandleDrag:
    """A handle's pose as the page last reported it."""

    handle: Handle
    position_m: np.ndarray
    rot: np.ndarray
    received_s: float  # time.perf_counter() when it arrived
    released: bool


@dataclass(frozen=True)
class _Ring:
    active_axes: tuple[bool, bool, bool]  # drei draws the ring about the one axis left out
    axis: int  # that axis, in the ring's frame (`ring_base_rotation`)
    at_cup: bool  # around the cup centre, else at the handle point
    angle: str  # the cup angle it turns (a `CupAngles` field)
    sign: int  # +1: the ring's axis is that angle's own, -1: its opposite


_RINGS = {
    Handle.TILT: _Ring((False, True, True), 0, True, "pitch_rad", 1),  # about -lateral
    Handle.TURN: _Ring((True, True, False), 2, False, "heading_rad", 1),  # about +z
    Handle.ROLL: _Ring((True, False, True), 1, True, "roll_rad", -1),  # about -long axis
}


def ring_base_rotation(handle: Handle, rot: np.ndarray) -> np.ndarray:
    """The frame a ring is placed in for a cup at `rot`. drei draws a ring's arc from its
    frame's next axis to the one after (x: y to z, y: z to x, z: x to y); each frame puts the
    arc where no arrow is. Tilt: x across the cup, the arc from the cup's tip down. Turn: z
    up, the arc between -x and -y. Roll: y along the cup, the arc from below to across."""
    if handle is Handle.TILT:
        angles = cup_angles(rot)
        unrolled = cup_rotation(CupAngles(angles.heading_rad, angles.pitch_rad, 0.0))
        return unrolled @ np.diag([-1.0, 1.0, -1.0])
    if handle is Handle.TURN:
        return np.diag([-1.0, -1.0, 1.0])
    return np.asarray(rot, dtype=float) @ np.diag([1.0, -1.0, -1.0])


def ring_angle_rad(axis: int, base_rot: np.ndarray, rot: np.ndarray) -> float:
    """How far a ring turned about its own `axis` (0, 1, 2: x, y, z) from `base_rot`."""
    turn = np.asarray(base_rot).T @ np.asarray(rot)  # a rotation about that axis
    after, before = (axis + 2) % 3, (axis + 1) % 3
    return float(np.arctan2(turn[after, before], turn[before, before]))


class TeachHandles:
    """The handles in `server`'s scene. viser calls back on its threads; `take_drag` hands
    the newest report to the simulation thread, which turns it into a goal (`goal_from`)."""

    def __init__(
        self,
        server: viser.ViserServer,
        config: HandlesConfig,
        on_release: Callable[[], None],
    ) -> None:
        self.config = config
        self._on_release = on_release
        self._lock = threading.Lock()
        self._latest: HandleDrag | None = None
        self._placed_pos_m = np.zeros(3)
        self._placed_rot = np.eye(3)
        self._ring_bases = {handle: np.eye(3) for handle in _RINGS}
        common = {
            "scale": config.size_px,
            "line_width": config.line_width_px,
            "fixed": True,
            "depth_test": False,
            "opacity": config.opacity,
            "disable_sliders": True,
        }
        self._controls = {
            Handle.MOVE: server.scene.add_transform_controls(
                "/handles/move", disable_rotations=True, **common
            )
        }
        for handle, ring in _RINGS.items():
            self._controls[handle] = server.scene.add_transform_controls(
                f"/handles/{handle.value}",
                active_axes=ring.active_axes,
                disable_axes=True,
                visible=handle is Handle.TILT,
                **common,
            )
        for handle, control in self._controls.items():
            control.on_update(self._callback(handle))

    def _callback(self, handle: Handle) -> Callable[[viser.TransformControlsEvent], object]:
        async def on_update(event: viser.TransformControlsEvent) -> None:
            # async: awaited on viser's event loop in order, so no update outruns its end.
            drag = HandleDrag(
                handle,
                np.array(event.target.position, dtype=float),
                quat_to_rotation(event.target.wxyz),
                time.perf_counter(),
                event.phase == "end",
            )
            with self._lock:
                self._latest = drag
            if drag.released:
                self._on_release()

        return on_update

    def take_drag(self) -> HandleDrag | None:
        """The newest report since the last call, if any."""
        with self._lock:
            drag, self._latest = self._latest, None
        return drag

    def show_rings(self, turn: bool, roll: bool) -> None:
        """Show the turn (yaw) ring and the roll ring, or hide them; the tilt ring stays."""
        self._controls[Handle.TURN].visible = turn
        self._controls[Handle.ROLL].visible = roll

    def place(self, pos_m: np.ndarray, rot: np.ndarray) -> None:
        """Put every handle at the handle point of a cup at (`pos_m`, `rot`)."""
        self._placed_pos_m = np.asarray(pos_m, dtype=float).copy()
        self._placed_rot = np.asarray(rot, dtype=float).copy()
        anchor_m = self._placed_pos_m + np.asarray(self.config.offset_m)
        move = self._controls[Handle.MOVE]
        move.position = anchor_m
        move.wxyz = np.array([1.0, 0.0, 0.0, 0.0])
        for handle, ring in _RINGS.items():
            base = ring_base_rotation(handle, self._placed_rot)
            self._ring_bases[handle] = base
            self._controls[handle].position = self._placed_pos_m if ring.at_cup else anchor_m
            self._controls[handle].wxyz = rotation_to_quat(base)

    def goal_from(self, drag: HandleDrag, limits: WorkspaceLimits) -> tuple[np.ndarray, np.ndarray]:
        """The cup goal a drag asks for: the move arrows set the position (the rotation as
        placed), a ring turns the cup as placed with it, about the ring's axis (tilt and roll
        kept in range)."""
        if drag.handle is Handle.MOVE:
            return drag.position_m - np.asarray(self.config.offset_m), self._placed_rot.copy()
        ring = _RINGS[drag.handle]
        ring_rad = ring_angle_rad(ring.axis, self._ring_bases[drag.handle], drag.rot)
        angles = turned(cup_angles(self._placed_rot), ring.angle, ring.sign * ring_rad)
        return self._placed_pos_m.copy(), cup_rotation(clamp_angles(angles, limits))

    def remove(self) -> None:
        for control in self._controls.values():
            control.remove()
