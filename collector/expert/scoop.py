"""A scripted scoop: eased cup-pose waypoints through the bowl, followed with IK.

The motion: come over the bowl, descend with the cup pitched tip-down, drag along the
floor towards the robot while flattening the pitch, tilt the cup up near the wall, lift
well above the rim and hold still.

Each segment's move is eased and starts before the previous one has ended, so the cup
never rests between waypoints: demonstrations that come to rest at the bottom of the
descent teach a policy to stand still there (docs/decisions/017-overlapping-scoop.md).

Frames: the drag direction `d` is horizontal, from the bowl centre towards the robot base;
a cup pitch p (rad, positive tip-down) gives the cup frame y = cos p d - sin p z_world and
z = sin p d + cos p z_world. Waypoints place the cup-centre site.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from collector.sim.bowl import floor_thickness_m, inner_radius_m, rim_height_m
from collector.sim.cup_frame import cup_rotation_along
from collector.sim.ik import SpoonIK
from collector.sim.scene import Scene
from collector.station import Station


@dataclass(frozen=True)
class ScoopParams:
    """One scoop's shape and timing; the expert varies these per episode."""

    entry_pitch_rad: float = np.deg2rad(40.0)
    drag_end_pitch_rad: float = np.deg2rad(10.0)
    lift_pitch_rad: float = np.deg2rad(-12.0)  # tip up while lifting keeps the food in
    approach_height_above_rim_m: float = 0.06
    floor_clearance_m: float = -0.003  # below the floor: the servo presses the cup on it
    wall_margin_m: float = 0.004
    lift_height_above_rim_m: float = 0.10
    lateral_offset_m: float = 0.0  # drag line shifted sideways from the bowl centre
    heading_offset_rad: float = 0.0  # drag direction turned from "towards the robot"
    approach_s: float = 2.0
    descend_s: float = 1.0
    drag_s: float = 1.6
    tilt_s: float = 0.6
    lift_s: float = 1.4
    hold_s: float = 2.0
    tremor_amplitude_m: float = 0.0  # smooth hand noise on the cup position, per axis; 0: none
    tremor_seed: int = 0  # frequencies and phases of that noise
    push_rad: float = 0.0  # std of white pushes on the joint servos per tick; 0: none


@dataclass(frozen=True)
class Waypoint:
    """Cup-centre pose to reach at `time_s` from the start of the scoop."""

    time_s: float
    pos_m: np.ndarray
    pitch_rad: float


def drag_direction(scene: Scene, params: ScoopParams) -> np.ndarray:
    """Horizontal unit vector from the bowl centre towards the robot base, turned by the
    heading offset."""
    towards_robot = -scene.bowl_xy_m / np.linalg.norm(scene.bowl_xy_m)
    cos, sin = np.cos(params.heading_offset_rad), np.sin(params.heading_offset_rad)
    return np.array(
        [
            cos * towards_robot[0] - sin * towards_robot[1],
            sin * towards_robot[0] + cos * towards_robot[1],
        ]
    )


def scoop_waypoints(scene: Scene, params: ScoopParams) -> list[Waypoint]:
    """Waypoints of the whole scoop for the scene's bowl, from above it to the hold."""
    bowl, spoon = scene.bowl, scene.spoon
    d = drag_direction(scene, params)
    lateral = np.array([-d[1], d[0]]) * params.lateral_offset_m
    floor_z = floor_thickness_m(bowl)
    rim_z = rim_height_m(bowl)
    half_length = spoon.cup_length_m / 2

    def low_z(pitch_rad: float) -> float:
        return (
            floor_z
            + params.floor_clearance_m
            + spoon.floor_thickness_m
            + half_length * abs(np.sin(pitch_rad))
        )

    reach_m = float(inner_radius_m(bowl, floor_z + 0.01)) - half_length - params.wall_margin_m
    start_s, end_s = -reach_m, reach_m

    def at(s_m: float, z_m: float) -> np.ndarray:
        xy = scene.bowl_xy_m + lateral + d * s_m
        return np.array([xy[0], xy[1], z_m])

    lift_s_m = end_s + 0.5 * (bowl.top_radius_m - bowl.floor_radius_m)
    timeline = [
        (
            params.approach_s,
            at(start_s, rim_z + params.approach_height_above_rim_m),
            params.entry_pitch_rad,
        ),
        (params.descend_s, at(start_s, low_z(params.entry_pitch_rad)), params.entry_pitch_rad),
        (params.drag_s, at(end_s, low_z(params.drag_end_pitch_rad)), params.drag_end_pitch_rad),
        (params.tilt_s, at(end_s, low_z(params.lift_pitch_rad) + 0.006), params.lift_pitch_rad),
        (
            params.lift_s,
            at(lift_s_m, rim_z + params.lift_height_above_rim_m),
            params.lift_pitch_rad,
        ),
        (
            params.hold_s,
            at(lift_s_m, rim_z + params.lift_height_above_rim_m),
            params.lift_pitch_rad,
        ),
    ]
    waypoints, elapsed_s = [], 0.0
    for duration_s, pos, pitch in timeline:
        elapsed_s += duration_s
        waypoints.append(Waypoint(elapsed_s, pos, pitch))
    return waypoints


def _smoothstep(fraction: float) -> float:
    return fraction * fraction * (3.0 - 2.0 * fraction)


BLEND_FRACTION = 0.3  # of the shorter neighbouring segment, by which segments overlap


def cup_pose_at(
    waypoints: list[Waypoint], start: Waypoint, time_s: float
) -> tuple[np.ndarray, float]:
    """Position and pitch at `time_s`: every segment's move eased (smoothstep), and each
    one starting before the previous one has ended (by `BLEND_FRACTION` of the shorter of
    the two), so the cup never comes to rest between waypoints."""
    points = [start, *waypoints]
    durations = [b.time_s - a.time_s for a, b in itertools.pairwise(points)]
    overlaps = (
        [0.0]
        + [BLEND_FRACTION * min(before, after) for before, after in itertools.pairwise(durations)]
        + [0.0]
    )
    pos, pitch = start.pos_m.copy(), start.pitch_rad
    for index, (a, b) in enumerate(itertools.pairwise(points)):
        begin_s = a.time_s - overlaps[index]
        end_s = b.time_s + overlaps[index + 1]
        blend = _smoothstep(float(np.clip((time_s - begin_s) / max(end_s - begin_s, 1e-9), 0, 1)))
        pos = pos + (b.pos_m - a.pos_m) * blend
        pitch = pitch + (b.pitch_rad - a.pitch_rad) * blend
    return pos, pitch


class HandTremor:
    """Smooth, slow noise of a hand holding a spoon, added to the cup-centre position.

    Per world axis a sum of three sines with frequencies (Hz) and phases drawn from the
    seed, scaled so no axis moves more than `amplitude_m` from the path, and faded in over
    `_TREMOR_FADE_IN_S` so the scoop starts exactly where the arm is.
    """

    def __init__(self, amplitude_m: float, seed: int) -> None:
        rng = np.random.default_rng(seed)
        self.amplitude_m = amplitude_m
        self.frequencies_hz = rng.uniform(*_TREMOR_FREQUENCY_RANGE_HZ, size=(3, 3))
        self.phases_rad = rng.uniform(0.0, 2 * np.pi, size=(3, 3))

    def offset_m(self, time_s: float) -> np.ndarray:
        """(3,) world offset of the cup centre at `time_s` from the start of the scoop."""
        fade = _smoothstep(min(time_s / _TREMOR_FADE_IN_S, 1.0))
        sines = np.sin(2 * np.pi * self.frequencies_hz * time_s + self.phases_rad)
        return self.amplitude_m * fade * sines.mean(axis=1)


_TREMOR_FREQUENCY_RANGE_HZ = (0.3, 1.5)
_TREMOR_FADE_IN_S = 0.5


def run_scoop(
    station: Station,
    scene: Scene,
    ik: SpoonIK,
    params: ScoopParams | None = None,
    on_tick: Callable[[], None] | None = None,
) -> None:
    """Drive `station` from its current pose through the scripted scoop and the hold, planned
    on `scene` (the bowl's true pose and the spoon's shape; the station's own scene in
    simulation), with `ik` for the station's arm. `on_tick` runs after every control tick."""
    params = params or ScoopParams()
    waypoints = scoop_waypoints(scene, params)
    start_pos, _ = ik.site_pose(station.joint_targets_rad)
    start = Waypoint(0.0, start_pos, params.entry_pitch_rad)
    d = drag_direction(scene, params)
    tremor = HandTremor(params.tremor_amplitude_m, params.tremor_seed)
    pushes = np.random.default_rng([params.tremor_seed, 1])
    q_target = station.joint_targets_rad
    dt_s = 1.0 / station.control_hz
    for tick in range(int(np.ceil(waypoints[-1].time_s / dt_s))):
        time_s = (tick + 1) * dt_s
        pos, pitch = cup_pose_at(waypoints, start, time_s)
        pos = pos + tremor.offset_m(time_s)
        q_target = ik.solve(q_target, pos, cup_rotation_along(d, pitch), dt_s)
        push = pushes.normal(0.0, params.push_rad, 6) if params.push_rad > 0 else None
        station.step(q_target, push)
        if on_tick is not None:
            on_tick()
