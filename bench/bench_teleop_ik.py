"""Teleop IK time per update: clamp, rate limit and `SpoonIK.solve` for one gizmo goal.

    .venv/bin/python bench/bench_teleop_ik.py [--updates 3000]

Drags the goal around a 10 cm circle above the bowl (tilting the cup as it goes), one
update per 60 Hz tick, and times what the controller does for each update before the
physics step: `clamp_position`, `step_towards` and the mink IK solve (daqp, 3 iterations).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import collector  # noqa: F401  (picks the offscreen GL backend)
from collector.sim.cup_frame import cup_rotation_along
from collector.sim.ik import SpoonIK
from collector.sim.robot import START_QPOS_RAD
from collector.teleop.limits import WorkspaceLimits, clamp_position, step_towards

DT_S = 1.0 / 60.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=3000)
    arguments = parser.parse_args()
    ik, limits = SpoonIK(), WorkspaceLimits()
    q_rad = START_QPOS_RAD.copy()
    pos_m, rot = ik.site_pose(q_rad)
    durations_s = []
    for update in range(arguments.updates):
        angle = 2 * np.pi * update / 240
        goal_m = np.array([0.1 * np.cos(angle), 0.5 + 0.1 * np.sin(angle), 0.12])
        goal_rot = cup_rotation_along(np.array([0.0, -1.0]), np.deg2rad(20 * np.sin(angle)))
        start_s = time.perf_counter()
        pos_m, rot = step_towards(
            pos_m, rot, clamp_position(goal_m, limits), goal_rot, DT_S, limits
        )
        q_rad = ik.solve(q_rad, pos_m, rot, DT_S)
        durations_s.append(time.perf_counter() - start_s)
    p50, p95 = np.percentile(np.array(durations_s[60:]) * 1e3, [50, 95])
    print(f"IK time per update ({arguments.updates} updates): p50 {p50:.2f} ms, p95 {p95:.2f} ms")


if __name__ == "__main__":
    main()
