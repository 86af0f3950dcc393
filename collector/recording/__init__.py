"""The avil recording format: one MCAP file per episode, readable without a simulator."""

from collector.recording import contract
from collector.recording.catalog import RecordingListing, delete_recording, list_recordings
from collector.recording.codecs import GROUND_TRUTH_TOPICS, REQUIRED_TOPICS, TopicCodec
from collector.recording.frame_ranges import FrameRange
from collector.recording.integrity import ChunkCheck
from collector.recording.metadata import EpisodeInfo, RecordingMetadata, RecoveryInfo
from collector.recording.reader import RecordedFrame, Recording, open_recording
from collector.recording.recovery import (
    RecoveryResult,
    recover_damaged,
    recover_folder,
    recover_partial,
)
from collector.recording.types import (
    BoxPx,
    CameraIntrinsics,
    FoodState,
    Outcome,
    RecordingError,
    SpoonTipPose,
)
from collector.recording.verify import VerifyReport, verify_recording
from collector.recording.writer import EpisodeWriter, EpisodeWriterConfig

__all__ = [
    "GROUND_TRUTH_TOPICS",
    "REQUIRED_TOPICS",
    "BoxPx",
    "CameraIntrinsics",
    "ChunkCheck",
    "EpisodeInfo",
    "EpisodeWriter",
    "EpisodeWriterConfig",
    "FoodState",
    "FrameRange",
    "Outcome",
    "RecordedFrame",
    "Recording",
    "RecordingError",
    "RecordingListing",
    "RecordingMetadata",
    "RecoveryInfo",
    "RecoveryResult",
    "SpoonTipPose",
    "TopicCodec",
    "VerifyReport",
    "contract",
    "delete_recording",
    "list_recordings",
    "open_recording",
    "recover_damaged",
    "recover_folder",
    "recover_partial",
    "verify_recording",
]
