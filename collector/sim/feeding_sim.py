"""`FeedingSim`: step the scene at a fixed control rate with joint position targets.

One control tick holds the targets for `physics_substeps` physics steps, ramping linearly
from the previous targets so a 60 Hz target stream drives the servos smoothly. The servos
get a velocity feed-forward, as a UR controller's joint servo does: a position servo
`kp (ctrl - q) - kv qdot` chasing a target moving at v lags it by (kv / kp) v, so the
command leads the ramp by that much and the arm follows its targets without lag.
"""

from __future__ import annotations

import itertools

import mujoco
import numpy as np

from collector.recording.types import FoodState
from collector.sim import collision
from collector.sim.food_bonds import FoodBonds
from collector.sim.food_state import food_state, success_score
from collector.sim.robot import START_QPOS_RAD
from collector.sim.scene import Scene

SETTLE_S = 0.8  # food falls into a heap before an episode starts
_FULL_STATE = mujoco.mjtState.mjSTATE_INTEGRATION  # all that the next step depends on


class FeedingSim:
    """The physics of one scene: reset, step with joint targets, read joints and food."""

    def __init__(self, scene: Scene, settle_s: float = SETTLE_S) -> None:
        self.scene = scene
        self.model = scene.model
        self.data = mujoco.MjData(scene.model)
        self._target_rad = START_QPOS_RAD.copy()
        self._ticks = 0
        self.bonds = FoodBonds(scene.model, scene.food)
        self._settled_states: dict[tuple[bytes, float], np.ndarray] = {}
        gains = self.model.actuator_gainprm[scene.actuator_ids, 0]
        self._lead_s = -self.model.actuator_biasprm[scene.actuator_ids, 2] / gains  # kv / kp
        self.reset(settle_s=settle_s)

    @property
    def control_period_s(self) -> float:
        return 1.0 / self.scene.config.control_rate_hz

    @property
    def ticks(self) -> int:
        """Control ticks since the end of the last reset; time is `ticks * control_period_s`."""
        return self._ticks

    @property
    def time_s(self) -> float:
        return self._ticks * self.control_period_s

    def reset(self, qpos_rad: np.ndarray | None = None, settle_s: float = SETTLE_S) -> None:
        """Put the arm at `qpos_rad` (default: the start pose), food back in the bowl, let the
        food settle for `settle_s` with the arm held still, then bond a cohesive food.

        The settling is deterministic, so its end state is kept per start pose and settling
        time: a second reset restores it instead of simulating the fall again, and the
        scene goes on exactly as after the first (the teleop page's R waits for no physics).
        """
        scene = self.scene
        mujoco.mj_resetData(self.model, self.data)
        start = START_QPOS_RAD if qpos_rad is None else np.asarray(qpos_rad, dtype=float)
        self.data.qpos[scene.joint_qpos_adr] = start
        self.data.ctrl[scene.actuator_ids] = start
        self._target_rad = start.copy()
        key = (start.tobytes(), settle_s)
        settled = self._settled_states.get(key)
        if settled is None:
            mujoco.mj_forward(self.model, self.data)
            for _ in range(round(settle_s / self.model.opt.timestep)):
                mujoco.mj_step(self.model, self.data)
            settled = np.empty(mujoco.mj_stateSize(self.model, _FULL_STATE))
            mujoco.mj_getState(self.model, self.data, settled, _FULL_STATE)
            self._settled_states[key] = settled
        else:
            mujoco.mj_setState(self.model, self.data, settled, _FULL_STATE)
        mujoco.mj_forward(self.model, self.data)
        self.bonds.form(self.data)
        self.data.time = 0.0
        self._ticks = 0

    def step(self, target_rad: np.ndarray, disturbance_rad: np.ndarray | None = None) -> None:
        """Advance one control tick towards the joint position targets (JOINT_NAMES order).
        `disturbance_rad` (6,) is added to the servo commands for this tick only, past the
        feed-forward: a push the servos then correct, not a target they follow."""
        target = np.asarray(target_rad, dtype=float)
        if target.shape != (len(self.scene.actuator_ids),) or not np.all(np.isfinite(target)):
            raise ValueError(f"joint targets must be 6 finite angles (rad), got {target!r}")
        previous = self._target_rad
        substeps = self.scene.config.physics_substeps
        lead_rad = self._lead_s * (target - previous) / self.control_period_s
        if disturbance_rad is not None:
            lead_rad = lead_rad + disturbance_rad
        for substep in range(1, substeps + 1):
            ramp = previous + (target - previous) * (substep / substeps)
            self.data.ctrl[self.scene.actuator_ids] = ramp + lead_rad
            mujoco.mj_step(self.model, self.data)
        self.bonds.tear(self.data)
        self._target_rad = target.copy()
        self._ticks += 1

    def follow(self, joints_rad: np.ndarray, ticks_per_frame: int) -> None:
        """Drive the arm through joint positions given per camera frame (frames, 6), as
        targets interpolated linearly over the `ticks_per_frame` ticks between frames: a
        recorded or generated trajectory replayed in the physics."""
        for previous, following in itertools.pairwise(np.asarray(joints_rad, dtype=float)):
            for tick in range(1, ticks_per_frame + 1):
                self.step(previous + (following - previous) * (tick / ticks_per_frame))

    def hold(self, duration_s: float) -> None:
        """Keep the current targets for `duration_s`."""
        for _ in range(round(duration_s / self.control_period_s)):
            self.step(self._target_rad)

    @property
    def joint_positions_rad(self) -> np.ndarray:
        return self.data.qpos[self.scene.joint_qpos_adr].copy()

    @property
    def joint_targets_rad(self) -> np.ndarray:
        return self._target_rad.copy()

    @property
    def food_positions_m(self) -> np.ndarray:
        """(N, 3) world positions of the food pieces."""
        adr = self.scene.food_qpos_adr
        return self.data.qpos[adr[:, None] + np.arange(3)].reshape(-1, 3).copy()

    def tip_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Spoon tip position (m) and orientation (3x3, cup frame axes) in the world."""
        site = self.scene.tip_site_id
        return self.data.site_xpos[site].copy(), self.data.site_xmat[site].reshape(3, 3).copy()

    def food_state(self) -> FoodState:
        """Counts of pieces in the spoon, in the bowl, spilled and elsewhere, now."""
        cup = self.scene.cup_body_id
        return food_state(
            self.scene,
            self.food_positions_m,
            self.data.xpos[cup],
            self.data.xmat[cup].reshape(3, 3),
            self.scene.T_world_bowl(self.data.qpos),
        )

    def success_score(self) -> float:
        """The paper's success score of the food state now (see `food_state`)."""
        return success_score(self.food_state(), self.scene.config.score)

    def spoon_or_arm_touches_bowl(self) -> bool:
        """Whether any arm or spoon geom is in contact with the bowl now. Vectorized over the
        contacts (hundreds with a heap of food): it is part of every tick's ground truth."""
        geoms = self.data.contact.geom[: self.data.ncon]  # (ncon, 2) geom ids
        on_bowl = self.model.geom_bodyid[geoms] == self.scene.bowl_body_id
        other_is_robot = self.model.geom_contype[geoms[:, ::-1]] == collision.ROBOT
        return bool(np.any(on_bowl & other_is_robot))

    def warning_counts(self) -> dict[str, int]:
        """MuJoCo warnings raised since the model was created, by name (non-zero only)."""
        return {
            name: int(self.data.warning[int(value)].number)
            for name, value in mujoco.mjtWarning.__members__.items()
            if name != "mjNWARNING" and self.data.warning[int(value)].number
        }

    def is_finite(self) -> bool:
        return bool(np.all(np.isfinite(self.data.qpos)) and np.all(np.isfinite(self.data.qvel)))
