"""Shared test setup: collector picks the offscreen GL backend before mujoco is imported."""

import collector  # noqa: F401  (sets MUJOCO_GL before any test module imports mujoco)
