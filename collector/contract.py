"""The recording contract: the single source of truth for what an avil recording holds.

Every package that writes or reads recordings imports names from here and spells none of
them again.
"""

from __future__ import annotations

JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
"""The six UR5e joints, in the order every joint vector uses (base to flange)."""
