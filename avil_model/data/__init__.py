"""Training data: episodes from recordings, bowl labels, samples and the augmentations."""

from avil_model.data.bowl_paint import BowlPaint
from avil_model.data.clutter_paste import ClutterPaste
from avil_model.data.colour_jitter import ColourJitter
from avil_model.data.episodes import Episode, load_episodes
from avil_model.data.history_slowdown import HistorySlowdown
from avil_model.data.joint_offset import JointOffset
from avil_model.data.labels import FrameLabel, recording_labels
from avil_model.data.samples import JointNormalization, SplitSamples, build_split, split_episodes
from avil_model.data.zoom_jitter import ZoomJitter

__all__ = [
    "BowlPaint",
    "ClutterPaste",
    "ColourJitter",
    "Episode",
    "FrameLabel",
    "HistorySlowdown",
    "JointNormalization",
    "JointOffset",
    "SplitSamples",
    "ZoomJitter",
    "build_split",
    "load_episodes",
    "recording_labels",
    "split_episodes",
]
