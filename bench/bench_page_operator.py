"""Demonstrations recorded through the teleop page by the Playwright operator: actions, wall
time and score per demonstration.

    .venv/bin/python bench/bench_page_operator.py [--episodes 3] [--sim-speed S]
        [--vary-scoop] [--food-pieces N] [--keep DIR]

Starts a `TeleopServer` on a free loopback port and a headless Chromium, and records
`--episodes` demos through the page (TG bowl, granular food, P1, P2, P3 in turn, seeds 0, 1,
…) with `collector.page_operator`: keyboard only, R, the scoop as jog-key sequences, R,
the default trim, K. Per demo it prints the key sequences of the scoop (plus the three
episode keys), the wall time from R to the saved file, and the automatic score; then the
median actions per demo, the median wall time per demo, the median simulated seconds
recorded before and after the default trim, the median share of the kept frames between
which the arm stands still, the pauses inside the demos (frame steps with the arm still
between its first motion and the idle tail: a policy trained on them stops there too), and
last the share of demos that score at least 0.7 (goal: at least 90 %).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

import numpy as np

from collector.page_operator.cli import PageRecordingConfig, describe, record_page_demos
from collector.recording import contract
from collector.recording.arm_motion import pause_frames, still_share
from collector.recording.reader import open_recording

GOOD_SCORE = 0.7


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--episodes", type=int, default=3, help="demos to record (default: %(default)s)"
    )
    parser.add_argument(
        "--food-pieces", type=int, default=None, help="food pieces (default: the food's own)"
    )
    parser.add_argument(
        "--keep", type=Path, help="record into this folder and keep the demos (default: a temp)"
    )
    parser.add_argument(
        "--sim-speed",
        type=float,
        default=PageRecordingConfig.sim_speed,
        help="the server's simulated seconds per wall second (default: %(default)s)",
    )
    parser.add_argument(
        "--vary-scoop",
        action="store_true",
        help="draw each demo's scoop from its seed, as the expert's are (default: one scoop)",
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as temp:
        config = PageRecordingConfig(
            args.keep or Path(temp),
            episodes=args.episodes,
            food_pieces=args.food_pieces,
            sim_speed=args.sim_speed,
            vary_scoop=args.vary_scoop,
        )
        demos = record_page_demos(config, on_demo=lambda demo: print(describe(demo), flush=True))
        kept_frames, still, pauses = [], [], []
        for demo in demos:
            with open_recording(demo.path) as recording:
                kept_frames.append(len(recording))
                joints_rad = np.array([f.joint_positions_rad for f in recording.iter_frames()])
            still.append(still_share(joints_rad))
            pauses.append(pause_frames(joints_rad))
    actions = [demo.actions + demo.episode_presses for demo in demos]
    print(
        f"actions per demo: {statistics.median(d.actions for d in demos):g} key sequences "
        f"of the scoop, {statistics.median(actions):g} with R, R and K (goal <= 8)"
    )
    print(f"wall time per demo: {statistics.median(d.wall_s for d in demos):.0f} s (median)")
    at_stop_s = statistics.median(d.frames_at_stop for d in demos) / contract.DEFAULT_CAMERA_HZ
    kept_s = statistics.median(kept_frames) / contract.DEFAULT_CAMERA_HZ
    print(f"simulated time per demo: {at_stop_s:.1f} s at the stop, {kept_s:.1f} s kept (median)")
    print(
        f"arm standing still between {100 * statistics.median(still):.0f} % of kept frames (median)"
    )
    paused = sum(count > 0 for count in pauses)
    print(
        f"pauses inside the demo: {paused}/{len(demos)} demos, {sum(pauses)} frame steps in all, "
        f"at most {max(pauses)} in one"
    )
    good = sum(demo.auto_score >= GOOD_SCORE for demo in demos)
    print(f"demos scoring >= {GOOD_SCORE:g}: {good}/{len(demos)} = {100 * good / len(demos):.0f} %")


if __name__ == "__main__":
    main()
