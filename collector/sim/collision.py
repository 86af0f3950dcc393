"""Collision groups of the scene, as MuJoCo contype/conaffinity bit masks.

Two geoms collide when `(a.contype & b.conaffinity) or (b.contype & a.conaffinity)`. With
these masks the environment never collides with itself (it is all static), the robot never
collides with itself (the controller keeps it clear, and it saves many contact checks),
and food collides with everything.
"""

from __future__ import annotations

import mujoco

ENVIRONMENT = 1  # table, bowl, distractors
ROBOT = 2  # arm links and the spoon
FOOD = 4  # food pieces

_CONAFFINITY = {
    ENVIRONMENT: ROBOT | FOOD,
    ROBOT: ENVIRONMENT | FOOD,
    FOOD: ENVIRONMENT | ROBOT | FOOD,
}


def assign(geom: mujoco.MjsGeom, group: int) -> None:
    """Make `geom` collide as a member of `group` (one of the constants above)."""
    geom.contype = group
    geom.conaffinity = _CONAFFINITY[group]


def make_visual_only(geom: mujoco.MjsGeom) -> None:
    """Make `geom` drawn but never touched."""
    geom.contype = 0
    geom.conaffinity = 0
