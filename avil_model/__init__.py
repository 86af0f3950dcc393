"""avil model: data loading, the AVIL network, training and evaluation."""

import collector  # noqa: F401  (picks MuJoCo's offscreen GL backend before mujoco loads)
