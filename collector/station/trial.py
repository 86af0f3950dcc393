"""`TrialStepper`: one scored trial on a station, stepped a camera frame at a time.

A trial is what the evaluation's rollout runs and what the Gymnasium environment's episode
is, so both step it through this one class: each `step_frame` servos the arm from the
targets it holds to the frame's joint targets over the frame's control ticks (a linear
ramp, one `Station.step` per tick), then checks the end. The trial ends once the spoon,
having been down in the bowl (cup below the rim), has been lifted `lift_clearance_m` above
the rim and held there `hold_s`, or after `timeout_s`. The station's success score of the
food state then is the trial's result; a spoon never lifted out and held has acquired
nothing: score 0. Everything is read from the station's ground truth, so the stepper drives
any `Station` that has it (a simulation) and never sees a simulator.

Contacts with the bowl are read after every tick until the first one (a touch can last a
single tick); after it, the ground truth is read once per frame, at its end.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from collector.recording.contract import DEFAULT_CAMERA_HZ
from collector.station.description import StationDescription
from collector.station.protocol import GroundTruth, Station


@dataclass(frozen=True)
class TrialConfig:
    """When a trial ends, and the frame rate it is stepped at (the recording rate)."""

    camera_hz: float = DEFAULT_CAMERA_HZ  # frames (policy steps) per second of station time
    timeout_s: float = 20.0  # station seconds before a trial is cut off
    lift_clearance_m: float = 0.05  # cup this far above the rim counts as lifted out
    hold_s: float = 1.5  # lifted this long ends the trial

    def __post_init__(self) -> None:
        if self.camera_hz <= 0 or self.timeout_s < 0 or self.hold_s <= 0:
            raise ValueError(
                f"a trial needs camera_hz > 0, timeout_s >= 0 and hold_s > 0; got "
                f"{self.camera_hz:g} Hz, {self.timeout_s:g} s and {self.hold_s:g} s"
            )

    @property
    def timeout_frames(self) -> int:
        return round(self.timeout_s * self.camera_hz)

    @property
    def hold_frames(self) -> int:
        return max(1, round(self.hold_s * self.camera_hz))


@dataclass(frozen=True)
class TrialResult:
    """One scored trial."""

    score: float  # the station's success score after lifting; 0 when never lifted and held
    in_spoon: int
    in_bowl: int
    spilled: int
    elsewhere: int
    lifted: bool  # the spoon was lifted out and held before the timeout
    touched_bowl: bool  # the arm or spoon touched the bowl at some point
    duration_s: float  # on the station's clock

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class TrialStepper:
    """Steps `station`, from the state it is in (freshly reset), one frame at a time until
    `done`; `result()` scores it. The station's camera rate must be the trial's, and the
    station must have ground truth."""

    def __init__(self, station: Station, config: TrialConfig) -> None:
        self.station = station
        self.config = config
        self.description = StationDescription.of(station)
        if self.description.camera_hz != config.camera_hz:
            raise ValueError(
                f"the trial steps at {config.camera_hz:g} Hz; the station's camera runs at "
                f"{self.description.camera_hz:g} Hz"
            )
        self._ticks_per_frame = self.description.ticks_per_frame
        self._truth = _ground_truth(station)
        self._frames = 0
        self._held_frames = 0
        self._touched = False
        self._entered = False

    @property
    def frame_index(self) -> int:
        """Frames stepped so far: the index of the frame the next `step_frame` acts on."""
        return self._frames

    @property
    def lifted_and_held(self) -> bool:
        """The spoon has been lifted out of the bowl and held: the trial's successful end."""
        return self._held_frames >= self.config.hold_frames

    @property
    def timed_out(self) -> bool:
        """The timeout has passed without the spoon lifted out and held."""
        return not self.lifted_and_held and self._frames >= self.config.timeout_frames

    @property
    def done(self) -> bool:
        return self.lifted_and_held or self._frames >= self.config.timeout_frames

    @property
    def ground_truth(self) -> GroundTruth:
        """The ground truth at the end of the last frame (after the start: the start's)."""
        return self._truth

    @property
    def touched_bowl(self) -> bool:
        return self._touched

    def step_frame(self, joint_targets_rad: np.ndarray) -> None:
        """Servo towards `joint_targets_rad` (6,) over this frame's control ticks, reaching
        them at its end, and check the trial's end."""
        if self.done:
            raise ValueError("the trial has ended; start a new one")
        station = self.station
        target = np.asarray(joint_targets_rad, dtype=float)
        start = station.joint_targets_rad
        ticks = self._ticks_per_frame
        for tick in range(1, ticks + 1):
            station.step(start + (target - start) * tick / ticks)
            if not self._touched or tick == ticks:
                self._truth = _ground_truth(station)
                self._touched = self._touched or self._truth.touches_bowl
        truth = self._truth
        self._frames += 1
        self._entered = self._entered or truth.cup_height_m < truth.rim_height_m
        lifted = self._entered and (
            truth.cup_height_m > truth.rim_height_m + self.config.lift_clearance_m
        )
        self._held_frames = self._held_frames + 1 if lifted else 0

    @property
    def score(self) -> float:
        """The trial's score as it stands: the success score once lifted and held, else 0."""
        return self._truth.success_score if self.lifted_and_held else 0.0

    def result(self) -> TrialResult:
        """The trial scored as it stands (its result once `done`)."""
        state = self._truth.food_state
        return TrialResult(
            score=self.score,
            in_spoon=state.in_spoon,
            in_bowl=state.in_bowl,
            spilled=state.spilled,
            elsewhere=state.elsewhere,
            lifted=self.lifted_and_held,
            touched_bowl=self._touched,
            duration_s=self.station.time_s,
        )


def _ground_truth(station: Station) -> GroundTruth:
    truth = station.ground_truth()
    if truth is None:
        raise ValueError("a trial ends and scores by the station's ground truth; it has none")
    return truth
