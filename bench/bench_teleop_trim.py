"""Recorded frames of one teleop demonstration before and after the default trim.

    .venv/bin/python bench/bench_teleop_trim.py [--lead-s 3] [--tail-s 10]

Records one episode through a `TeleopSession` on the default scene (TG bowl, granular food,
P1) the way an operator's looks: R, `--lead-s` of the arm standing still (reaching for the
mouse), the scripted expert's scoop (`collector.expert.scoop`) given to the teleop
controller as cup goals tick by tick, then `--tail-s` of the arm held before Stop. It prints
the frames from R to Stop (what the recorder wrote before it waited for the first motion),
the frames written (the lead-in cut to `STILL_START_S`), and the frames the default trim
keeps (the idle tail cut to `SessionConfig.tail_kept_s`), all at 30 Hz in simulation time,
the data warnings of the episode, and checks the saved file with `verify_recording`.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import collector  # noqa: F401  (picks the offscreen GL backend)
from collector.expert.scoop import (
    ScoopParams,
    Waypoint,
    cup_pose_at,
    drag_direction,
    scoop_waypoints,
)
from collector.recording.reader import open_recording
from collector.recording.verify import verify_recording
from collector.sim.cup_frame import cup_rotation_along
from collector.sim.scene_config import SceneConfig
from collector.teleop.session import SessionConfig, TeleopSession


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--lead-s", type=float, default=3.0, help="still arm after R (default: %(default)s)"
    )
    parser.add_argument(
        "--tail-s", type=float, default=10.0, help="held arm before Stop (default: %(default)s)"
    )
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        session = TeleopSession(SessionConfig(folder=Path(folder)), SceneConfig())
        try:
            session.start()
            hz = session.station.control_hz
            for _ in range(round(arguments.lead_s * hz)):
                session.tick()
            scoop(session, ScoopParams(hold_s=0.0))
            for _ in range(round(arguments.tail_s * hz)):
                session.tick()
            since_r = round(session.station.time_s * session.station.camera_hz) + 1
            score = session.stop()
            review = session.review
            assert review is not None
            written, kept = review.frame_count, review.kept
            warnings = [warning.describe() for warning in review.warnings] or ["none"]
            path = session.save()
            report = verify_recording(path)
            with open_recording(path) as saved:
                assert len(saved) == kept.count
        finally:
            session.close()
    camera_hz = session.station.camera_hz
    print(f"R to Stop:            {since_r:5d} frames ({since_r / camera_hz:5.1f} s)")
    print(f"written (lead-in cut): {written:4d} frames ({written / camera_hz:5.1f} s)")
    print(
        f"after the default trim: {kept.count:3d} frames ({kept.count / camera_hz:5.1f} s), "
        f"frames {kept.first}-{kept.last}; score {score:g}; verify {'ok' if report.ok else report}"
    )
    print(f"data warnings: {'; '.join(warnings)}")
    print(f"frames per demonstration: {since_r} from R to Stop, {kept.count} after trimming")


def scoop(session: TeleopSession, params: ScoopParams) -> None:
    """Give the controller the scripted scoop's cup pose of every tick, from where it is."""
    scene, controller = session.scene, session.controller
    waypoints = scoop_waypoints(scene, params)
    start = Waypoint(0.0, controller.goal_pose[0], params.entry_pitch_rad)
    direction = drag_direction(scene, params)
    dt_s = 1.0 / session.station.control_hz
    ticks = round(waypoints[-1].time_s / dt_s)
    for tick in range(ticks):
        pos_m, pitch_rad = cup_pose_at(waypoints, start, (tick + 1) * dt_s)
        controller.set_goal_pose(pos_m, cup_rotation_along(direction, pitch_rad))
        session.tick()


if __name__ == "__main__":
    main()
