"""Capture: a running feeding station recorded into one episode file."""

from collector.capture.episode_recorder import EpisodeRecorder, RecorderConfig

__all__ = ["EpisodeRecorder", "RecorderConfig"]
