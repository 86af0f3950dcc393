"""Inverse kinematics of the spoon: a cup pose in, the next joint targets out (mink)."""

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


class SpoonIK:
    """Differential IK over the arm model, joints limited in range and speed."""

    def __init__(self, robot_mjcf: Path | None = None, config: IKConfig | None = None) -> None:
        self.config = config or IKConfig()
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
