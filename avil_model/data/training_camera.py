"""The camera a checkpoint's training data came from: camera rate, control rate, intrinsics.

The head predicts joint displacements per camera frame, so a policy trained on 15 Hz frames
moves half as fast as it should at 30 Hz; f1 learned where the bowl appears through one
camera's intrinsics. Training refuses recordings that disagree on these
(`avil_model.data.episodes`), the checkpoint's sidecar records the values they share under
`TRAINING_CAMERA_KEY`, and evaluation refuses to run a checkpoint at other ones
(`avil_model.evaluation.compatibility`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from collector.recording.reader import Recording
from collector.recording.types import CameraIntrinsics

TRAINING_CAMERA_KEY = "training_camera"
"""Sidecar key: `TrainingCamera.to_dict()` of the training episodes."""
RATE_TOLERANCE_HZ = 1e-6  # rates closer than this are the same rate
INTRINSICS_TOLERANCE_PX = 1e-3  # focal lengths and principal points closer than this agree


@dataclass(frozen=True)
class FieldDifference:
    """One field on which two `TrainingCamera`s disagree."""

    name: str  # "camera_hz", "control_hz" or an intrinsics field such as "fx_px"
    ours: float
    theirs: float


@dataclass(frozen=True)
class TrainingCamera:
    """The rates and pinhole intrinsics that every episode of a training run shares."""

    camera_hz: float  # camera frames per second: one policy step each
    control_hz: float  # joint-target updates per second
    intrinsics: CameraIntrinsics

    @classmethod
    def of_recording(cls, recording: Recording) -> TrainingCamera:
        return cls(recording.camera_hz, recording.metadata.info.control_hz, recording.camera)

    def to_dict(self) -> dict[str, Any]:
        return {
            "camera_hz": self.camera_hz,
            "control_hz": self.control_hz,
            "intrinsics": dataclasses.asdict(self.intrinsics),
        }

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> TrainingCamera:
        """The inverse of `to_dict`; a missing or unknown key is a KeyError or TypeError."""
        return cls(
            float(values["camera_hz"]),
            float(values["control_hz"]),
            CameraIntrinsics(**values["intrinsics"]),
        )

    def differences(self, other: TrainingCamera) -> list[FieldDifference]:
        """The fields where `other` differs beyond the tolerances: the rates first, then the
        intrinsics in `CameraIntrinsics` order."""
        compared = [
            ("camera_hz", self.camera_hz, other.camera_hz, RATE_TOLERANCE_HZ),
            ("control_hz", self.control_hz, other.control_hz, RATE_TOLERANCE_HZ),
        ] + [
            (
                field.name,
                getattr(self.intrinsics, field.name),
                getattr(other.intrinsics, field.name),
                INTRINSICS_TOLERANCE_PX,
            )
            for field in dataclasses.fields(CameraIntrinsics)
        ]
        return [
            FieldDifference(name, ours, theirs)
            for name, ours, theirs, tolerance in compared
            if not math.isclose(ours, theirs, rel_tol=0.0, abs_tol=tolerance)
        ]
