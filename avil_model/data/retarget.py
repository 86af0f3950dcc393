"""Stage 2's demonstrations carried to bowls where none stood: each training episode
retargeted to virtual bowl placements over a table region.

Scooping is the same motion relative to the bowl wherever the bowl stands on the flat
table, and the UR arm's shoulder pan turns the whole arm about the base's vertical axis. A
demonstration with its bowl at radius r and bearing b becomes one with the bowl at r', b':
the spoon's path is moved out by r' - r along the bowl's bearing (differential IK follows
it) and turned by b' - b on the shoulder pan (exact: the pan is that rotation). Both by a
share w of the move that grows smoothly over the approach's duration, from 0 at the start
pose every demonstration shares to 1 once the spoon is over the bowl's rim, so the virtual
episode starts where the real ones start, bends towards the virtual bowl from its first
motion, and scoops it as the demonstration scooped its own. The images stay as recorded;
the head sees f1's centroid moved by the image shift of the bowl's centre, corrected by
how far f1's centroid sits from the projected centre where the demos' bowls stood
(`avil_model.data.centroid_anchor`).

A placement whose centre falls outside the image is not used, and a retarget the arm
cannot follow (the IK misses the moved position by more than `position_tolerance_m`, a
step nears a singularity, a joint moves faster than the arm's teleop and expert speed
limit) is dropped. This module runs the arm's kinematics and reads the bowl's placement
and the simulated scene's camera from the recordings' scene metadata, so it needs
recordings that carry both (every simulated one does).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from avil_model.data.episodes import Episode
from avil_model.data.samples import RetargetedEpisode, first_motion_frame
from avil_model.data.training_camera import TrainingCamera
from avil_model.errors import TrainingInputError
from collector.recording import contract
from collector.sim.camera import T_world_optical, project_points
from collector.sim.ik import SpoonIK
from collector.sim.scene_config import SceneConfig
from collector.sim.table_region import TableRegion

IK_CATCH_UP_SOLVES = 4  # extra IK steps a frame may take before its miss counts
PLACEMENT_DRAW_ROUNDS = 64  # rounds of candidate placements drawn for a demo's share


@dataclass(frozen=True)
class RetargetConfig:
    """Where virtual bowls stand and how closely the arm must follow a moved path."""

    placements_per_episode: int
    region: TableRegion
    plane_height_m: float = 0.03  # height at which the bowl's centre is projected
    position_tolerance_m: float = 0.005  # the largest IK miss of a moved spoon position
    # The fastest a moved joint may go: the speed limit of the IK that teleop and the
    # scripted expert drive the arm with (2 rad/s), and the measured joints' overshoot of it.
    max_joint_speed_rad_s: float = 2.5
    # Reach a virtual bowl only from the demos whose bowl stood within this of the demo bowl
    # nearest it (the smallest moves, and the approach of the demos there); None: from all.
    nearest_margin_m: float | None = None
    seed: int = 0


def retarget_episodes(
    episodes: list[Episode],
    camera: TrainingCamera,
    config: RetargetConfig,
    progress: Callable[[int, int], None] | None = None,
) -> list[RetargetedEpisode]:
    """`config.placements_per_episode` retargets of each episode, placements drawn
    uniformly over `config.region` or, with `config.nearest_margin_m`, over the part of it
    nearest the episode's bowl (seeded), those the arm cannot follow left out;
    `progress(done, total)` after each episode. Every episode's scene metadata is checked
    before the first retarget: a one-line `TrainingInputError` names one that lacks it."""
    sources = [(_scene_of(episode), _placed_bowl_xy_m(episode)) for episode in episodes]
    bowls_xy_m = np.array([bowl_xy_m for _, bowl_xy_m in sources]).reshape(-1, 2)
    rng = np.random.default_rng(config.seed)
    ticks_per_frame = max(1, round(camera.control_hz / camera.camera_hz))
    solvers: dict[str | None, SpoonIK] = {}
    retargeted = []
    for index, (episode, (scene, bowl_xy_m)) in enumerate(zip(episodes, sources, strict=True)):
        key = None if scene.robot_mjcf is None else str(scene.robot_mjcf)
        ik = solvers.setdefault(key, SpoonIK(scene.robot_mjcf))
        T_world_cam = T_world_optical(scene.camera)
        rim_radius_m = scene.conditions.bowls[scene.bowl].top_radius_m
        source_px = _bowl_px(bowl_xy_m, config, T_world_cam, camera)
        shares = approach_shares(episode.joints_rad, ik, bowl_xy_m, rim_radius_m)
        if shares is None:
            continue
        for target_xy_m in _placements(config, bowl_xy_m, bowls_xy_m, rng):
            target_px = _bowl_px(target_xy_m, config, T_world_cam, camera)
            if not _in_view(target_px, camera):
                continue
            joints_rad = retarget_joints(
                episode.joints_rad,
                ik,
                bowl_xy_m,
                target_xy_m,
                shares,
                ticks_per_frame / camera.control_hz,
                ticks_per_frame,
                config.position_tolerance_m,
                config.max_joint_speed_rad_s,
            )
            if joints_rad is not None:
                size_px = _size_px(camera)
                retargeted.append(
                    RetargetedEpisode(
                        index, target_xy_m, joints_rad, target_px / size_px, source_px / size_px
                    )
                )
        if progress is not None:
            progress(index + 1, len(episodes))
    return retargeted


def retarget_joints(
    joints_rad: np.ndarray,
    ik: SpoonIK,
    bowl_xy_m: np.ndarray,
    target_xy_m: np.ndarray,
    shares: np.ndarray,
    frame_s: float,
    ticks_per_frame: int,
    position_tolerance_m: float,
    max_joint_speed_rad_s: float,
) -> np.ndarray | None:
    """(frames, 6) joints of the demonstration `joints_rad` (bowl at `bowl_xy_m`) moved to
    a bowl at `target_xy_m` by the share of the move at each frame (`approach_shares`), or
    None where the arm cannot follow: the IK misses, a step nears a singularity, or a joint
    would move faster than `max_joint_speed_rad_s`."""
    radius_m, bearing_rad = math.hypot(*bowl_xy_m), math.atan2(bowl_xy_m[1], bowl_xy_m[0])
    radial_shift_m = math.hypot(*target_xy_m) - radius_m
    turn_rad = _wrapped(math.atan2(target_xy_m[1], target_xy_m[0]) - bearing_rad)
    outward = np.array([math.cos(bearing_rad), math.sin(bearing_rad), 0.0])
    moved = np.array(joints_rad, dtype=float)
    unturned = moved[0].copy()
    for frame, (joints, share) in enumerate(zip(joints_rad, shares, strict=True)):
        if share == 0.0:
            unturned = np.array(joints, dtype=float)
            continue
        position_m, rotation = ik.site_pose(joints)
        target_m = position_m + share * radial_shift_m * outward
        before = unturned
        for _ in range(ticks_per_frame):
            unturned = ik.solve(unturned, target_m, rotation, frame_s / ticks_per_frame)
        miss_m = np.linalg.norm(ik.site_pose(unturned)[0] - target_m)
        for _ in range(IK_CATCH_UP_SOLVES):
            if miss_m <= position_tolerance_m:
                break
            unturned = ik.solve(unturned, target_m, rotation, frame_s / ticks_per_frame)
            miss_m = np.linalg.norm(ik.site_pose(unturned)[0] - target_m)
        if miss_m > position_tolerance_m or ik.branch_change(before, unturned) is not None:
            return None
        moved[frame] = unturned
        moved[frame, 0] += share * turn_rad
    if np.abs(np.diff(moved, axis=0)).max(initial=0.0) > max_joint_speed_rad_s * frame_s:
        return None
    return moved


def approach_shares(
    joints_rad: np.ndarray, ik: SpoonIK, bowl_xy_m: np.ndarray, rim_radius_m: float
) -> np.ndarray | None:
    """(frames,) share of the move at each frame: 0 until the arm first moves, then rising
    smoothly (a smoothstep in time) to 1 at the first frame with the IK site over the
    bowl's rim, 1 from there on; None for a demonstration that never comes over the rim.

    Spread over the whole approach, the move adds at most 1.5 x turn / approach duration
    (the smoothstep's steepest slope) to the shoulder pan's own speed."""
    start = first_motion_frame(joints_rad)
    over_rim = [
        np.linalg.norm(ik.site_pose(joints)[0][:2] - bowl_xy_m) <= rim_radius_m
        for joints in joints_rad
    ]
    if not any(over_rim[start:]):
        return None
    rim = start + int(np.argmax(over_rim[start:]))
    progress = np.clip((np.arange(len(joints_rad)) - start) / max(rim - start, 1), 0.0, 1.0)
    return progress * progress * (3.0 - 2.0 * progress)


def _placements(
    config: RetargetConfig,
    bowl_xy_m: np.ndarray,
    bowls_xy_m: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """(n, 2) virtual bowl placements for the demo whose bowl stood at `bowl_xy_m`:
    `config.placements_per_episode` uniform over the region, or, with a nearest margin,
    uniform over the part of it where this bowl is within the margin of the nearest of
    `bowls_xy_m` (fewer where that part is too small to draw them from)."""
    count = config.placements_per_episode
    if config.nearest_margin_m is None:
        return config.region.uniform_points(count, rng)
    kept: list[np.ndarray] = []
    for _ in range(PLACEMENT_DRAW_ROUNDS):
        points_m = config.region.uniform_points(4 * count, rng)
        nearest_m = np.linalg.norm(points_m[:, None] - bowls_xy_m[None], axis=2).min(axis=1)
        own_m = np.linalg.norm(points_m - bowl_xy_m, axis=1)
        kept.extend(points_m[own_m <= nearest_m + config.nearest_margin_m])
        if len(kept) >= count:
            break
    return np.array(kept[:count]).reshape(-1, 2)


def _bowl_px(
    xy_m: np.ndarray, config: RetargetConfig, T_world_cam: np.ndarray, camera: TrainingCamera
) -> np.ndarray:
    point_m = np.array([xy_m[0], xy_m[1], config.plane_height_m])
    return project_points(point_m, T_world_cam, camera.intrinsics)[0][0]


def _size_px(camera: TrainingCamera) -> np.ndarray:
    return np.array([camera.intrinsics.width_px, camera.intrinsics.height_px], dtype=float)


def _in_view(bowl_px: np.ndarray, camera: TrainingCamera) -> bool:
    """Whether a bowl centre projects inside the image, where f1 can see the bowl."""
    return bool(np.all((bowl_px >= 0.0) & (bowl_px <= _size_px(camera))))


def _wrapped(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi


def _scene_of(episode: Episode) -> SceneConfig:
    try:
        return SceneConfig.from_dict(episode.scene_config)
    except (TypeError, ValueError, KeyError) as error:
        raise TrainingInputError(
            f"{episode.path}: retargeting needs a simulated scene's metadata ({error})"
        ) from error


def _placed_bowl_xy_m(episode: Episode) -> np.ndarray:
    placed = episode.scene_config.get(contract.SCENE_KEY_PLACED_BOWL_XY)
    if placed is None:
        raise TrainingInputError(
            f"{episode.path}: retargeting needs where the bowl stood "
            f"({contract.SCENE_KEY_PLACED_BOWL_XY} in the scene metadata), and it is missing"
        )
    return np.asarray(placed, dtype=float)
