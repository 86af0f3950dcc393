"""`NearestDemoPolicy`: replay the demonstration nearest to this episode's first image.

The example of a policy of your own. It is written against the Gymnasium environment's
spaces alone (`collector.env.spaces`): it reads the observation's image and returns joint
targets in the action space, so it runs in `avil/Scoop-v0` as it is and in `avil-eval`
through `GymnasiumPolicy`:

    env = gymnasium.make("avil/Scoop-v0", bowl="TG", food="granular", position="P3")
    policy = NearestDemoPolicy.from_folder(Path("recordings"), env.action_space)
    observation, info = env.reset(seed=0)
    policy.reset()
    while True:
        observation, reward, terminated, truncated, info = env.step(policy.act(observation))
        if terminated or truncated:
            break

    avil-eval --output eval/replay --policy avil_model.evaluation.nearest_demo_policy:make_policy \\
        --policy-option recordings=recordings/

On its first frame it picks the demonstration whose first camera frame is nearest to the
observed one (the mean squared difference at `THUMBNAIL_PX`): on the static camera the
bowl's place, size and colour dominate that difference. It then returns that
demonstration's recorded joint positions, one frame further each step, and holds the last.
It is open loop after the first frame, and the recorded joints are where the arm was, not
where its servos were told to go, so it presses less on the bowl than the demonstrator did.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from gymnasium import spaces

from avil_model.evaluation.gymnasium_policy import GymnasiumPolicy
from collector.env.spaces import IMAGE_KEY, action_space, joint_limits_rad
from collector.recording import contract, list_recordings, open_recording

THUMBNAIL_PX = (40, 30)  # width, height the first frames are compared at


@dataclass(frozen=True)
class Demonstration:
    """What the policy keeps of one recording."""

    path: Path
    thumbnail: np.ndarray  # (30, 40, 3) float32, the first frame at THUMBNAIL_PX
    joint_positions_rad: np.ndarray  # (frames, 6), every frame's joints


def thumbnail(rgb: np.ndarray) -> np.ndarray:
    return cv2.resize(rgb, THUMBNAIL_PX, interpolation=cv2.INTER_AREA).astype(np.float32)


def read_demonstrations(
    folder: Path, camera_hz: float = contract.DEFAULT_CAMERA_HZ
) -> list[Demonstration]:
    """The folder's readable recordings at `camera_hz`; a one-line error when it has none,
    or one at another rate (its joints would replay at the wrong speed)."""
    demos = []
    for listing in list_recordings(folder):
        if listing.problem is not None:
            continue
        with open_recording(listing.path) as recording:
            if recording.camera_hz != camera_hz:
                raise ValueError(
                    f"{listing.path}: recorded at {recording.camera_hz:g} Hz; the policy "
                    f"replays at {camera_hz:g} Hz"
                )
            frames = list(recording.iter_frames())
            first = thumbnail(frames[0].rgb())
            joints = np.stack([frame.joint_positions_rad for frame in frames])
        demos.append(Demonstration(listing.path, first, joints))
    if not demos:
        raise ValueError(f"{folder}: no readable recordings to replay")
    return demos


class NearestDemoPolicy:
    """Replays the recorded joints of the demonstration nearest to the first observation."""

    name = "nearest-demo"

    def __init__(self, demos: list[Demonstration], action_space: spaces.Box) -> None:
        if not demos:
            raise ValueError("no demonstrations to replay")
        self.demos = demos
        self.action_space = action_space
        self.chosen: Demonstration | None = None  # this episode's, after its first act
        self._step = 0

    @classmethod
    def from_folder(cls, folder: Path, action_space: spaces.Box) -> NearestDemoPolicy:
        return cls(read_demonstrations(folder), action_space)

    def reset(self) -> None:
        self.chosen = None
        self._step = 0

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        if self.chosen is None:
            seen = thumbnail(observation[IMAGE_KEY])
            distances = [float(np.mean((demo.thumbnail - seen) ** 2)) for demo in self.demos]
            self.chosen = self.demos[int(np.argmin(distances))]
        joints = self.chosen.joint_positions_rad
        self._step += 1
        target = joints[min(self._step, len(joints) - 1)]
        return np.clip(target, self.action_space.low, self.action_space.high)


def make_policy(recordings: str) -> GymnasiumPolicy:
    """The `avil-eval --policy` factory: the demonstrations in the folder `recordings`."""
    space = action_space(joint_limits_rad())
    return GymnasiumPolicy(NearestDemoPolicy.from_folder(Path(recordings), space))
