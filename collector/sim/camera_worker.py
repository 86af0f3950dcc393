"""Render camera frames on a second core while the physics goes on.

Software OpenGL costs ~15 ms a frame, as much as the physics of a simulated frame, so the
camera renders state snapshots in a worker thread (MuJoCo releases the GIL in both). The
snapshot is taken at the frame's exact simulated time; when the worker falls behind,
`submit` blocks, so the simulation waits for the camera and no frame is ever skipped.
An OpenGL context belongs to the thread that made it, so the worker makes its own.
"""

from __future__ import annotations

import queue
import threading
from dataclasses import dataclass

import mujoco
import numpy as np

from collector.sim.render import SceneCamera, pose_at
from collector.sim.scene import Scene


@dataclass(frozen=True)
class RenderedFrame:
    """An image of the scene camera and the simulation state it shows, at one instant."""

    frame_index: int
    rgb: np.ndarray  # (H, W, 3) uint8
    qpos: np.ndarray  # the full state snapshot the image was rendered from
    tip_pos_m: np.ndarray  # spoon tip, world frame
    tip_rot: np.ndarray  # 3x3, the tip site's (cup) axes in the world
    cup_pos_m: np.ndarray  # spoon cup body, world frame
    cup_rot: np.ndarray


class CameraWorker:
    """Renders submitted snapshots in order on its own thread; use as a context manager."""

    def __init__(self, scene: Scene, max_pending: int = 2) -> None:
        self._scene = scene
        self._requests: queue.Queue[tuple[int, np.ndarray] | None] = queue.Queue(max_pending)
        self._results: queue.Queue[RenderedFrame | BaseException] = queue.Queue()
        self._thread = threading.Thread(target=self._run, name="camera-worker", daemon=True)
        self._thread.start()

    def submit(self, frame_index: int, data: mujoco.MjData) -> None:
        """Snapshot `data` now and queue it for rendering (blocks while the worker is behind)."""
        self._requests.put((frame_index, data.qpos.copy()))

    def ready(self) -> list[RenderedFrame]:
        """Frames rendered so far and not yet taken, oldest first."""
        frames = []
        while True:
            try:
                frames.append(self._unwrap(self._results.get_nowait()))
            except queue.Empty:
                return frames

    def drain(self) -> list[RenderedFrame]:
        """Wait for every submitted frame and return those not yet taken."""
        self._requests.join()
        return self.ready()

    def close(self) -> None:
        if self._thread.is_alive():
            self._requests.put(None)
            self._thread.join()

    def __enter__(self) -> CameraWorker:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    @staticmethod
    def _unwrap(item: RenderedFrame | BaseException) -> RenderedFrame:
        if isinstance(item, BaseException):
            raise RuntimeError(f"camera worker failed: {item}") from item
        return item

    def _run(self) -> None:
        model = self._scene.model
        data = mujoco.MjData(model)
        camera = None
        try:
            camera = SceneCamera(self._scene)
            while (request := self._requests.get()) is not None:
                frame_index, qpos = request
                pose_at(model, data, qpos)
                self._results.put(self._frame(frame_index, camera.render_rgb(data), data))
                self._requests.task_done()
        except BaseException as error:  # surfaced to the caller by ready()/drain()
            self._results.put(error)
            self._drain_requests()
        finally:
            if camera is not None:
                camera.close()

    def _frame(self, frame_index: int, rgb: np.ndarray, data: mujoco.MjData) -> RenderedFrame:
        tip, cup = self._scene.tip_site_id, self._scene.cup_body_id
        return RenderedFrame(
            frame_index=frame_index,
            rgb=rgb,
            qpos=data.qpos.copy(),
            tip_pos_m=data.site_xpos[tip].copy(),
            tip_rot=data.site_xmat[tip].reshape(3, 3).copy(),
            cup_pos_m=data.xpos[cup].copy(),
            cup_rot=data.xmat[cup].reshape(3, 3).copy(),
        )

    def _drain_requests(self) -> None:
        while True:
            try:
                self._requests.get_nowait()
                self._requests.task_done()
            except queue.Empty:
                return
