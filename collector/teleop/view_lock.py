"""`ViewLock`: keep the page's view still while teaching, so screen directions stay put.

viser has no switch for its camera controls, so the lock uses what it has:
- a drag that misses every handle lands on an invisible backdrop sphere around the scene,
  a draggable scene node: viser's camera does not move during a scene-node drag;
- the orbit distance is pinned (min = max), so the mouse wheel cannot zoom;
- any other camera move (viser's W A S D Q E and arrow keys) is put back by the server.
Unlocked, the backdrop goes and the camera moves freely again. A page that opens while the
view is locked is held at the page's first viewpoint; locking later holds each page where
its view is at that moment.
"""

from __future__ import annotations

import threading

import numpy as np
import viser

_BACKDROP = "/view_lock_backdrop"
_BACKDROP_RADIUS_M = 20.0  # around the scene and the camera
_DRAG_BUTTONS = ("left", "middle", "right")
_MOVED_M = 1e-4  # camera position or look-at change that counts as a move
_FREE_ORBIT_M = (0.01, 1e4)  # viser's own orbit distance limits


class ViewLock:
    """Locks or frees the view of every client of `server`, and of clients that join; those
    are held at `first_view_m`: the camera position and the point it looks at."""

    def __init__(
        self,
        server: viser.ViserServer,
        locked: bool,
        first_view_m: tuple[tuple[float, float, float], tuple[float, float, float]],
    ) -> None:
        self._server = server
        self._first_view_m = (np.array(first_view_m[0]), np.array(first_view_m[1]))
        self._lock = threading.Lock()
        self._locked = False
        self._poses: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._watched: set[int] = set()
        self._reported: set[int] = set()  # clients whose page has sent its camera
        self._backdrop: viser.IcosphereHandle | None = None
        server.on_client_connect(self._watch)
        self.set_locked(locked)

    @property
    def locked(self) -> bool:
        return self._locked

    def set_locked(self, locked: bool) -> None:
        with self._lock:
            self._locked = locked
            self._poses.clear()
        if locked and self._backdrop is None:
            self._backdrop = self._server.scene.add_icosphere(
                _BACKDROP,
                radius=_BACKDROP_RADIUS_M,
                color=(0, 0, 0),
                subdivisions=1,  # 80 faces: nothing to see, little for a software renderer
                opacity=0.0,
                side="back",
                cast_shadow=False,
                receive_shadow=False,
            )
            for button in _DRAG_BUTTONS:
                self._backdrop.on_drag(button)(_ignore_drag)
        elif not locked and self._backdrop is not None:
            self._backdrop.remove()
            self._backdrop = None
        for client in self._server.get_clients().values():
            self._watch(client)
            if client.client_id not in self._reported:
                continue
            if locked:
                self._hold(client)
            else:
                _set_orbit_distance(client, *_FREE_ORBIT_M)

    def _watch(self, client: viser.ClientHandle) -> None:
        if client.client_id in self._watched:
            return
        self._watched.add(client.client_id)
        if self._locked:
            with self._lock:
                self._poses[client.client_id] = self._first_view_m
        client.camera.on_update(lambda camera: self._on_camera(camera.client))

    def _on_camera(self, client: viser.ClientHandle) -> None:
        self._reported.add(client.client_id)
        if self._locked:
            self._hold(client)

    def _hold(self, client: viser.ClientHandle) -> None:
        """Remember the client's view the first time, put it back every later time."""
        camera = client.camera
        position, look_at = np.array(camera.position), np.array(camera.look_at)
        with self._lock:
            pose = self._poses.setdefault(client.client_id, (position, look_at))
        held_position, held_look_at = pose
        distance_m = float(np.linalg.norm(held_position - held_look_at))
        _set_orbit_distance(client, distance_m, distance_m)
        moved = max(
            float(np.linalg.norm(position - held_position)),
            float(np.linalg.norm(look_at - held_look_at)),
        )
        if moved > _MOVED_M:
            with client.atomic():
                camera.position = held_position  # moves the look-at point along
                camera.look_at = held_look_at


def _ignore_drag(_event: viser.SceneNodeDragEvent) -> None:
    """The backdrop takes drags only to keep the camera still."""


def _set_orbit_distance(client: viser.ClientHandle, low_m: float, high_m: float) -> None:
    camera = client.camera
    if low_m > camera.max_orbit_distance:
        camera.max_orbit_distance = high_m
        camera.min_orbit_distance = low_m
    else:
        camera.min_orbit_distance = low_m
        camera.max_orbit_distance = high_m
