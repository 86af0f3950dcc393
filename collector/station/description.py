"""`StationDescription`: what a policy may know of a station before its first frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from collector.recording.types import CameraIntrinsics
from collector.station.protocol import Station


@dataclass(frozen=True)
class StationDescription:
    """The station's camera and rates: no scene conditions, no ground truth."""

    camera: CameraIntrinsics
    T_world_cam: np.ndarray  # 4x4, the camera's optical frame in the world (robot base) frame
    camera_hz: float
    control_hz: float

    @classmethod
    def of(cls, station: Station) -> StationDescription:
        return cls(
            camera=station.camera,
            T_world_cam=np.array(station.T_world_cam, dtype=float),
            camera_hz=station.camera_hz,
            control_hz=station.control_hz,
        )

    @property
    def ticks_per_frame(self) -> int:
        """Control ticks per camera frame; the camera rate must divide the control rate."""
        ratio = self.control_hz / self.camera_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"camera_hz {self.camera_hz:g} must divide the control rate {self.control_hz:g} Hz"
            )
        return round(ratio)
