"""Where the teleoperated spoon may go, and how fast its commanded pose may move.

The operator's handles can be dragged anywhere, through the table, out of the arm's reach or
into the bowl's wall; the commanded cup pose never is. `clamp_position` pulls a goal into the
workspace, `BowlKeepOut` keeps the cup out of the bowl's wall and floor, `clamp_angles` keeps
the tilt and roll in range, and `step_towards` moves the command towards the goal at bounded
linear and angular speed, so the arm follows smoothly and never jumps. The `*_violation`
functions name the limit a target breaks, for a refused key jog. Positions are of the
cup-centre site, world frame (origin at the robot base on the table top, +z up); rotations
are 3x3, cup axes in the world.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import mujoco
import numpy as np

from collector.sim.bowl import floor_thickness_m, rim_height_m
from collector.sim.cup_frame import CupAngles, cup_angles, cup_rotation
from collector.sim.scene import Scene


@dataclass(frozen=True)
class WorkspaceLimits:
    """The box-and-shell the cup centre stays in, and the command's speed limits."""

    min_height_m: float = 0.006  # above the table top: the cup floor can still touch a bowl's
    max_height_m: float = 0.70
    shoulder_m: tuple[float, float, float] = (0.0, 0.0, 0.163)  # UR5e shoulder joint
    max_reach_m: float = 0.80  # cup centre from the shoulder; the arm is stretched at ~0.95
    min_radius_m: float = 0.18  # cup centre from the base's vertical axis
    max_speed_m_s: float = 0.40
    max_angular_speed_rad_s: float = 1.5
    min_pitch_rad: float = float(np.deg2rad(-45.0))  # tip up, as when lifting food
    max_pitch_rad: float = float(np.deg2rad(75.0))  # tip down; the angles degenerate at 90°
    max_roll_rad: float = float(np.deg2rad(60.0))


def clamp_position(goal_pos_m: np.ndarray, limits: WorkspaceLimits) -> np.ndarray:
    """The workspace point nearest `goal_pos_m` (up to the order of the limits)."""
    pos = np.asarray(goal_pos_m, dtype=float).copy()
    shoulder = np.asarray(limits.shoulder_m)
    from_shoulder = pos - shoulder
    distance = float(np.linalg.norm(from_shoulder))
    if distance > limits.max_reach_m:
        pos = shoulder + from_shoulder * (limits.max_reach_m / distance)
    radius = float(np.hypot(pos[0], pos[1]))
    if radius < limits.min_radius_m:
        direction = pos[:2] / radius if radius > 1e-9 else np.array([0.0, 1.0])
        pos[:2] = direction * limits.min_radius_m
    pos[2] = float(np.clip(pos[2], limits.min_height_m, limits.max_height_m))
    return pos


def position_violation(pos_m: np.ndarray, limits: WorkspaceLimits) -> str | None:
    """The workspace limit `pos_m` breaks, in words ("out of the arm's reach"), or None."""
    pos = np.asarray(pos_m, dtype=float)
    tolerance_m = 1e-9
    if np.linalg.norm(pos - np.asarray(limits.shoulder_m)) > limits.max_reach_m + tolerance_m:
        return f"out of the arm's reach ({limits.max_reach_m:g} m from the shoulder)"
    if np.hypot(pos[0], pos[1]) < limits.min_radius_m - tolerance_m:
        return f"too close to the robot's base (under {limits.min_radius_m:g} m)"
    if pos[2] < limits.min_height_m - tolerance_m:
        return "below the table top"
    if pos[2] > limits.max_height_m + tolerance_m:
        return f"above the highest allowed point ({limits.max_height_m:g} m)"
    return None


def clamp_angles(angles: CupAngles, limits: WorkspaceLimits) -> CupAngles:
    """`angles` with the tilt and the roll in their ranges."""
    return CupAngles(
        angles.heading_rad,
        float(np.clip(angles.pitch_rad, limits.min_pitch_rad, limits.max_pitch_rad)),
        float(np.clip(angles.roll_rad, -limits.max_roll_rad, limits.max_roll_rad)),
    )


def clamp_rotation(rot: np.ndarray, limits: WorkspaceLimits) -> np.ndarray:
    """`rot` itself when its tilt and roll are in range, else the nearest one that is."""
    angles = cup_angles(rot)
    clamped = clamp_angles(angles, limits)
    return np.asarray(rot, dtype=float).copy() if clamped == angles else cup_rotation(clamped)


def angles_violation(
    angles: CupAngles, from_angles: CupAngles, limits: WorkspaceLimits
) -> str | None:
    """The angle limit a turn from `from_angles` to `angles` breaks further, or None (a turn
    back towards the range is always allowed)."""
    pitch_low, pitch_high = limits.min_pitch_rad, limits.max_pitch_rad
    if angles.pitch_rad > pitch_high and angles.pitch_rad > from_angles.pitch_rad:
        return f"tilted past {np.rad2deg(pitch_high):.0f}° tip down"
    if angles.pitch_rad < pitch_low and angles.pitch_rad < from_angles.pitch_rad:
        return f"tilted past {-np.rad2deg(pitch_low):.0f}° tip up"
    roll_limit = limits.max_roll_rad
    if abs(angles.roll_rad) > roll_limit and abs(angles.roll_rad) > abs(from_angles.roll_rad):
        return f"rolled past ±{np.rad2deg(roll_limit):.0f}°"
    return None


_ON_SURFACE_M = 1e-9  # a point `BowlKeepOut.clamp` put on a surface is on its allowed side


class BowlRegion(enum.Enum):
    INSIDE = "inside the bowl"
    ABOVE = "above the rim"
    OUTSIDE = "outside the bowl"
    WALL = "in the bowl's wall"


@dataclass(frozen=True)
class BowlKeepOut:
    """The bowl as the cup centre must stay clear of it: its wall (a flared shell) and its
    floor. Radii are from the bowl's vertical axis, heights above the table top.

    The cup stays on the side of the wall it is on: inside, it reaches outside only over the
    rim, and outside, inside only over the rim. `clamp` moves a point in the wall to the
    nearest allowed surface on that side, so a drag pressed into the wall slides along it."""

    center_xy_m: tuple[float, float]
    floor_radius_m: float  # inner radius at the floor
    top_radius_m: float  # inner radius at the rim
    floor_z_m: float  # top of the bowl's floor
    rim_z_m: float
    wall_m: float  # from the inner surface to the outer one
    clearance_m: float  # of the cup centre from the wall: half the cup's length and a margin
    cup_floor_m: float  # from the cup-centre site down to the cup's underside
    cup_half_length_m: float
    press_m: float = 0.003  # below the floor: the servo presses the cup on it, as the expert

    @classmethod
    def of_scene(cls, scene: Scene, margin_m: float = 0.004) -> BowlKeepOut:
        bowl, spoon = scene.bowl, scene.spoon
        half_length_m = spoon.cup_length_m / 2
        return cls(
            center_xy_m=(float(scene.bowl_xy_m[0]), float(scene.bowl_xy_m[1])),
            floor_radius_m=bowl.floor_radius_m,
            top_radius_m=bowl.top_radius_m,
            floor_z_m=floor_thickness_m(bowl),
            rim_z_m=rim_height_m(bowl),
            wall_m=1.5 * bowl.wall_thickness_m,
            clearance_m=half_length_m + margin_m,
            cup_floor_m=spoon.floor_thickness_m,
            cup_half_length_m=half_length_m,
        )

    def _radius_m(self, pos: np.ndarray) -> float:
        return float(np.hypot(pos[0] - self.center_xy_m[0], pos[1] - self.center_xy_m[1]))

    def _inner_radius_m(self, z_m: float) -> float:
        fraction = np.clip((z_m - self.floor_z_m) / (self.rim_z_m - self.floor_z_m), 0.0, 1.0)
        return float(self.floor_radius_m + fraction * (self.top_radius_m - self.floor_radius_m))

    def _inside_max_m(self, z_m: float) -> float:
        return self._inner_radius_m(z_m) - self.clearance_m

    def _outside_min_m(self, z_m: float) -> float:
        return self._inner_radius_m(z_m) + self.wall_m + self.clearance_m

    @property
    def _above_m(self) -> float:
        return self.rim_z_m + self.clearance_m

    def floor_min_z_m(self, pitch_rad: float) -> float:
        """The lowest cup centre inside the bowl at a tilt: the cup's lower end on the floor."""
        return (
            self.floor_z_m
            + self.cup_floor_m
            + self.cup_half_length_m * abs(np.sin(pitch_rad))
            - self.press_m
        )

    def region(self, pos_m: np.ndarray) -> BowlRegion:
        pos = np.asarray(pos_m, dtype=float)
        if pos[2] >= self._above_m - _ON_SURFACE_M:
            return BowlRegion.ABOVE
        radius_m = self._radius_m(pos)
        if radius_m <= self._inside_max_m(pos[2]) + _ON_SURFACE_M:
            return BowlRegion.INSIDE
        if radius_m >= self._outside_min_m(pos[2]) - _ON_SURFACE_M:
            return BowlRegion.OUTSIDE
        return BowlRegion.WALL

    def _allowed(self, from_pos_m: np.ndarray) -> set[BowlRegion]:
        side = self.region(from_pos_m)
        if side is BowlRegion.INSIDE:
            return {BowlRegion.INSIDE, BowlRegion.ABOVE}
        if side is BowlRegion.OUTSIDE:
            return {BowlRegion.OUTSIDE, BowlRegion.ABOVE}
        return {BowlRegion.INSIDE, BowlRegion.ABOVE, BowlRegion.OUTSIDE}

    def violation(self, pos_m: np.ndarray, from_pos_m: np.ndarray, pitch_rad: float) -> str | None:
        """What moving the cup centre from `from_pos_m` to `pos_m` breaks, or None."""
        pos = np.asarray(pos_m, dtype=float)
        region = self.region(pos)
        if region not in self._allowed(from_pos_m):
            return "into the bowl's wall (lift it over the rim)"
        if region is BowlRegion.INSIDE and pos[2] < self.floor_min_z_m(pitch_rad) - 1e-9:
            return "through the bowl's floor"
        return None

    def clamp(self, pos_m: np.ndarray, from_pos_m: np.ndarray, pitch_rad: float) -> np.ndarray:
        """The allowed point nearest `pos_m`, for a cup coming from `from_pos_m`."""
        pos = np.asarray(pos_m, dtype=float).copy()
        allowed = self._allowed(from_pos_m)
        region = self.region(pos)
        if region in allowed:
            if region is BowlRegion.INSIDE:
                pos[2] = max(pos[2], self.floor_min_z_m(pitch_rad))
            return pos
        offset_xy = pos[:2] - np.asarray(self.center_xy_m)
        radius_m = float(np.linalg.norm(offset_xy))
        direction = offset_xy / radius_m if radius_m > 1e-9 else np.array([1.0, 0.0])
        candidates = []
        if BowlRegion.INSIDE in allowed:
            inside = pos.copy()
            inside[2] = max(pos[2], self.floor_min_z_m(pitch_rad))
            inside_radius_m = max(self._inside_max_m(inside[2]), 0.0)
            inside[:2] = np.asarray(self.center_xy_m) + direction * min(radius_m, inside_radius_m)
            candidates.append(inside)
        if BowlRegion.OUTSIDE in allowed:
            outside = pos.copy()
            outside[:2] = np.asarray(self.center_xy_m) + direction * self._outside_min_m(pos[2])
            candidates.append(outside)
        above = pos.copy()
        above[2] = self._above_m
        candidates.append(above)
        return min(candidates, key=lambda point: float(np.linalg.norm(point - pos)))


def step_towards(
    pos_m: np.ndarray,
    rot: np.ndarray,
    goal_pos_m: np.ndarray,
    goal_rot: np.ndarray,
    dt_s: float,
    limits: WorkspaceLimits,
) -> tuple[np.ndarray, np.ndarray]:
    """The pose one tick of `dt_s` from (`pos_m`, `rot`) towards the goal, moving at most
    `max_speed_m_s` and turning at most `max_angular_speed_rad_s`."""
    offset = np.asarray(goal_pos_m, dtype=float) - pos_m
    distance = float(np.linalg.norm(offset))
    max_step_m = limits.max_speed_m_s * dt_s
    next_pos = pos_m + (offset if distance <= max_step_m else offset * (max_step_m / distance))

    quat = rotation_to_quat(rot)
    rotation_vector = _rotation_vector(rot, goal_rot)
    angle = float(np.linalg.norm(rotation_vector))
    max_turn_rad = limits.max_angular_speed_rad_s * dt_s
    if angle > max_turn_rad:
        rotation_vector *= max_turn_rad / angle
    mujoco.mju_quatIntegrate(quat, rotation_vector, 1.0)
    return next_pos, quat_to_rotation(quat)


def _rotation_vector(rot: np.ndarray, to_rot: np.ndarray) -> np.ndarray:
    """The rotation from `rot` to `to_rot` as axis times angle, in `rot`'s frame."""
    rotation_vector = np.zeros(3)
    mujoco.mju_subQuat(rotation_vector, rotation_to_quat(to_rot), rotation_to_quat(rot))
    return rotation_vector


def turn_rad(rot: np.ndarray, to_rot: np.ndarray) -> float:
    """The angle of the rotation from `rot` to `to_rot` (3x3 each)."""
    return float(np.linalg.norm(_rotation_vector(rot, to_rot)))


def rotation_to_quat(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a 3x3 rotation."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rot, dtype=float).ravel())
    return quat


def quat_to_rotation(quat_wxyz: np.ndarray) -> np.ndarray:
    """3x3 rotation of a quaternion (w, x, y, z), normalised first."""
    quat = np.asarray(quat_wxyz, dtype=float)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat / np.linalg.norm(quat))
    return rot.reshape(3, 3)
