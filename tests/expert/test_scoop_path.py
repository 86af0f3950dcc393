"""The scripted scoop's path: it starts where the arm is, ends on the last waypoint, and
never comes to rest between waypoints (a demonstration that rests there teaches a policy
a standstill to creep into)."""

from __future__ import annotations

import numpy as np

from collector.expert.scoop import Waypoint, cup_pose_at

START = Waypoint(0.0, np.array([0.0, 0.4, 0.3]), 0.7)
WAYPOINTS = [
    Waypoint(2.0, np.array([0.0, 0.5, 0.12]), 0.7),  # above the bowl
    Waypoint(3.0, np.array([0.0, 0.53, 0.02]), 0.7),  # down at the far side
    Waypoint(4.6, np.array([0.0, 0.47, 0.02]), 0.2),  # dragged towards the robot
    Waypoint(6.0, np.array([0.0, 0.47, 0.16]), -0.2),  # lifted
    Waypoint(8.0, np.array([0.0, 0.47, 0.16]), -0.2),  # held
]
DT_S = 0.01


def speed_m_per_s(time_s: float) -> float:
    before, _ = cup_pose_at(WAYPOINTS, START, time_s - DT_S)
    after, _ = cup_pose_at(WAYPOINTS, START, time_s + DT_S)
    return float(np.linalg.norm(after - before) / (2 * DT_S))


def test_the_path_starts_at_the_arm_and_ends_held_on_the_last_waypoint() -> None:
    pos, pitch = cup_pose_at(WAYPOINTS, START, 0.0)
    np.testing.assert_allclose(pos, START.pos_m)
    assert pitch == START.pitch_rad
    for time_s in (7.5, 8.0, 9.0):
        pos, pitch = cup_pose_at(WAYPOINTS, START, time_s)
        np.testing.assert_allclose(pos, WAYPOINTS[-1].pos_m)
        assert np.isclose(pitch, WAYPOINTS[-1].pitch_rad)
    assert speed_m_per_s(7.5) == 0.0


def test_the_cup_never_rests_between_waypoints() -> None:
    times_s = np.arange(0.2, WAYPOINTS[-2].time_s, 0.05)
    speeds = np.array([speed_m_per_s(t) for t in times_s])
    assert speeds.min() > 0.1 * speeds.mean(), times_s[speeds.argmin()]
    for waypoint in WAYPOINTS[:3]:
        assert speed_m_per_s(waypoint.time_s) > 0.1 * speeds.mean()
