"""Browser teleoperation: a person drags the spoon in a viser page and records episodes."""

from collector.teleop.server import TeleopServer, TeleopServerConfig
from collector.teleop.session import EpisodeState, SessionConfig, TeleopSession

__all__ = ["EpisodeState", "SessionConfig", "TeleopServer", "TeleopServerConfig", "TeleopSession"]
