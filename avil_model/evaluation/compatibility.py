"""Refuse to evaluate a checkpoint at another camera rate, control rate or camera than the
ones it was trained on.

The head's outputs are joint displacements per camera frame, and f1 learned where the bowl
appears through the training camera's intrinsics, so such an evaluation would run without
error and score a policy that is not the trained one.
"""

from __future__ import annotations

from pathlib import Path

from avil_model.checkpoint import read_model
from avil_model.data.training_camera import TRAINING_CAMERA_KEY, FieldDifference, TrainingCamera
from avil_model.errors import CheckpointError
from avil_model.evaluation.rollout import RolloutConfig
from collector.sim.camera import intrinsics_from_config
from collector.sim.scene_config import SceneConfig


def evaluated_camera(rollout: RolloutConfig, scene: SceneConfig) -> TrainingCamera:
    """What an evaluation runs at: the rollout's camera rate, the scene's control rate and
    the intrinsics of the scene camera."""
    return TrainingCamera(
        rollout.camera_hz, scene.control_rate_hz, intrinsics_from_config(scene.camera)
    )


def require_matching_camera(
    checkpoint: Path | None, rollout: RolloutConfig, scene: SceneConfig | None = None
) -> None:
    """A one-line `CheckpointError` naming each differing field and both values when
    `checkpoint` was trained at other rates or intrinsics than `rollout` and `scene` (the
    default scene: the one every trial runs in) give; nothing without a checkpoint."""
    if checkpoint is None:
        return
    differences = checkpoint_camera(checkpoint).differences(
        evaluated_camera(rollout, scene or SceneConfig())
    )
    if differences:
        raise CheckpointError(
            f"{checkpoint}: {'; '.join(_describe(differences))}; retrain on recordings made "
            "at this evaluation's rates and camera"
        )


def _describe(differences: list[FieldDifference]) -> list[str]:
    by_name = {difference.name: difference for difference in differences}
    clauses = []
    if camera := by_name.pop("camera_hz", None):
        clauses.append(
            f"the checkpoint was trained on {camera.ours:g} Hz camera frames but this "
            f"evaluation runs the camera at {camera.theirs:g} Hz"
        )
    if control := by_name.pop("control_hz", None):
        clauses.append(
            f"the checkpoint was trained at a {control.ours:g} Hz control rate but this "
            f"evaluation's scene controls at {control.theirs:g} Hz"
        )
    if by_name:
        trained = ", ".join(f"{d.name} {d.ours:g}" for d in by_name.values())
        scene = ", ".join(f"{d.name} {d.theirs:g}" for d in by_name.values())
        clauses.append(
            f"the checkpoint was trained on camera intrinsics {trained} but this evaluation's "
            f"scene camera has {scene}"
        )
    return clauses


def checkpoint_camera(checkpoint_dir: Path) -> TrainingCamera:
    """The training camera a checkpoint's sidecar records."""
    _weights, sidecar = read_model(Path(checkpoint_dir))
    try:
        return TrainingCamera.from_dict(sidecar[TRAINING_CAMERA_KEY])
    except (KeyError, TypeError, ValueError) as error:
        raise CheckpointError(
            f"{checkpoint_dir}: the checkpoint's {TRAINING_CAMERA_KEY} is missing or malformed "
            f"({error!r}); retrain with avil-train"
        ) from error
