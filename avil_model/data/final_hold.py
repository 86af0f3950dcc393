"""Where a demonstration's final hold begins, so stage 2 can leave most of it out.

A scoop ends with the spoon lifted above the bowl and held there (the scripted expert holds
2 s, a person as long as they like), about a quarter of a demonstration's frames. Trained on
all of it, the head learns "spoon above the bowl, barely moving: stay", and the approach
comes to the same place a few centimetres from the hold pose (its end sits above the bowl's
far side, the hold above the near side): a policy running where no demonstration stood can
take its arrival for the hold and wait there instead of descending. A trial counts a scoop
once the spoon has stayed lifted out for its hold time, whatever the arm does then, so the
policy needs the start of the hold, not all of it.

The final hold is the run of frames at the end with the spoon's IK site within
`FINAL_HOLD_RADIUS_M` of where it ends: the hold's hand tremor and the servos' settling
stay within it, the lift's last centimetres of motion do not.
"""

from __future__ import annotations

import numpy as np

from collector.sim.ik import SpoonIK

FINAL_HOLD_RADIUS_M = 0.03


def final_hold_start(joints_rad: np.ndarray, ik: SpoonIK) -> int:
    """The first frame of the final hold of (frames, 6) joints: every frame from it on has
    the IK site within `FINAL_HOLD_RADIUS_M` of the last frame's; 0 for no frames."""
    if len(joints_rad) == 0:
        return 0
    sites_m = np.array([ik.site_pose(joints)[0] for joints in joints_rad])
    away = np.linalg.norm(sites_m - sites_m[-1], axis=1) > FINAL_HOLD_RADIUS_M
    moving = np.flatnonzero(away)
    return int(moving[-1]) + 1 if moving.size else 0


def sample_end_frames(
    trajectories_rad: list[np.ndarray], ik: SpoonIK, hold_kept_frames: int
) -> list[int]:
    """For each (frames, 6) trajectory, the frame after its last stage-2 sample: the final
    hold's first `hold_kept_frames` frames are kept, the rest left out."""
    return [final_hold_start(joints, ik) + hold_kept_frames for joints in trajectories_rad]
