"""Inverse kinematics of the spoon: a cup pose in, the next joint targets out (mink).

The UR arm reaches most poses in eight ways (shoulder left or right, elbow up or down, wrist
flipped or not); one branch meets another only at a singularity, where the arm's Jacobian
loses rank. A differential IK never jumps between branches, but a target that another branch
would reach drives it into a singularity, where the joints swing fast for little motion of
the spoon (the wrist flips). `SpoonIK.branch_change` names the singularity a step enters, so
a caller can hold the arm on its branch instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mink
import mujoco
import numpy as np

from collector.recording.contract import JOINT_NAMES
from collector.sim.robot import START_QPOS_RAD
from collector.sim.scene import build_arm_model
from collector.sim.spoon import CUP_CENTER_SITE


@dataclass(frozen=True)
class IKConfig:
    """Weights and limits of the differential IK (mink with the daqp QP solver: a fraction of a
    millisecond per iteration, so several fit in every 60 Hz tick)."""

    frame_site: str = CUP_CENTER_SITE  # the spoon site whose pose the target sets
    position_cost: float = 1.0  # per metre
    orientation_cost: float = 0.3  # per radian
    posture_cost: float = 1e-3  # pull towards the start pose, resolves redundancy
    damping: float = 1e-4
    iterations_per_tick: int = 3
    max_joint_speed_rad_s: float = 2.0


@dataclass(frozen=True)
class BranchMargins:
    """How near each singularity the arm may come. The scripted scoops keep the wrist point
    over 0.3 m from the shoulder axis and both sines above 0.7, everywhere on the table."""

    shoulder_m: float = 0.06  # wrist point from the plane of the shoulder axes
    elbow: float = 0.15  # |sin| of the elbow angle: about 9° from a straight arm
    wrist: float = 0.20  # |sin| of wrist 2: about 12° from wrist 1 and 3 aligned


@dataclass(frozen=True)
class ArmBranch:
    """Signed distances of a joint vector from the UR arm's three singularities; their signs
    name its IK branch. The arm's Jacobian determinant is their product times the lengths of
    the upper arm and the forearm."""

    shoulder_m: float
    elbow: float  # sin of the elbow angle
    wrist: float  # sin of wrist 2

    def distances(self) -> tuple[float, float, float]:
        return self.shoulder_m, self.elbow, self.wrist


BRANCH_REASONS = (  # what nearing each singularity means for the operator, in distances order
    "the wrist would pass over the shoulder axis; move the cup away from the base",
    "the arm would straighten; move the cup closer",
    "the wrist would flip; tilt or turn the cup back",
)


class SpoonIK:
    """Differential IK over the arm model, joints limited in range and speed."""

    def __init__(
        self,
        robot_mjcf: Path | None = None,
        config: IKConfig | None = None,
        margins: BranchMargins | None = None,
    ) -> None:
        self.config = config or IKConfig()
        self.margins = margins or BranchMargins()
        self.model = build_arm_model(robot_mjcf)
        self._configuration = mink.Configuration(self.model)
        self._frame_task = mink.FrameTask(
            self.config.frame_site,
            "site",
            position_cost=self.config.position_cost,
            orientation_cost=self.config.orientation_cost,
        )
        posture = mink.PostureTask(self.model, cost=self.config.posture_cost)
        posture.set_target(START_QPOS_RAD)
        self._tasks = [self._frame_task, posture]
        speeds = {name: self.config.max_joint_speed_rad_s for name in JOINT_NAMES}
        self._limits = [mink.ConfigurationLimit(self.model), mink.VelocityLimit(self.model, speeds)]
        self._site_id = self.model.site(self.config.frame_site).id
        # Link lengths of Menagerie's UR model, in the bodies' offsets along their z axes.
        self._upper_arm_m = float(self.model.body("forearm_link").pos[2])
        self._forearm_m = float(self.model.body("wrist_1_link").pos[2])
        self._wrist_2_m = float(self.model.body("wrist_3_link").pos[2])

    def solve(
        self,
        q_current_rad: np.ndarray,
        target_pos_m: np.ndarray,
        target_rot: np.ndarray,
        dt_s: float,
    ) -> np.ndarray:
        """Joint targets one control tick of `dt_s` ahead, moving the site towards the target
        pose (world position and 3x3 rotation); never faster than the speed limit."""
        configuration = self._configuration
        configuration.update(np.asarray(q_current_rad, dtype=float))
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.asarray(target_rot, dtype=float).ravel())
        self._frame_task.set_target(
            mink.SE3.from_rotation_and_translation(
                mink.SO3(quat), np.asarray(target_pos_m, dtype=float)
            )
        )
        step_s = dt_s / self.config.iterations_per_tick
        for _ in range(self.config.iterations_per_tick):
            velocity = mink.solve_ik(
                configuration,
                self._tasks,
                step_s,
                solver="daqp",
                damping=self.config.damping,
                limits=self._limits,
            )
            configuration.integrate_inplace(velocity, step_s)
        return configuration.q.copy()

    def site_pose(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Forward kinematics: world position and 3x3 rotation of the IK site at `q_rad`."""
        self._configuration.update(np.asarray(q_rad, dtype=float))
        data = self._configuration.data
        return data.site_xpos[self._site_id].copy(), data.site_xmat[self._site_id].reshape(
            3, 3
        ).copy()

    def branch(self, q_rad: np.ndarray) -> ArmBranch:
        """Where `q_rad` is relative to the shoulder, elbow and wrist singularities."""
        q = np.asarray(q_rad, dtype=float)
        lift, elbow, wrist_1, wrist_2 = q[1], q[2], q[3], q[4]
        shoulder_m = (
            -self._upper_arm_m * np.cos(lift)
            - self._forearm_m * np.cos(lift + elbow)
            + self._wrist_2_m * np.sin(lift + elbow + wrist_1)
        )
        return ArmBranch(float(shoulder_m), float(np.sin(elbow)), float(np.sin(wrist_2)))

    def branch_change(self, q_from_rad: np.ndarray, q_to_rad: np.ndarray) -> str | None:
        """What a step from `q_from_rad` to `q_to_rad` would do wrong, or None: cross into
        another IK branch, or come nearer a singularity than the margins allow. A step that
        moves away from a singularity is always fine, even inside a margin."""
        margins = (self.margins.shoulder_m, self.margins.elbow, self.margins.wrist)
        before = self.branch(q_from_rad).distances()
        after = self.branch(q_to_rad).distances()
        for reason, margin, start, end in zip(BRANCH_REASONS, margins, before, after, strict=True):
            crossed = start * end < 0.0
            nearer = abs(end) < margin and abs(end) < abs(start)
            if crossed or nearer:
                return reason
        return None
