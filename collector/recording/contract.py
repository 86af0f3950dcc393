"""The recording contract: the single source of truth for what an avil recording holds.

Every package that writes or reads recordings imports names from here and spells none of
them again.

An avil recording is one MCAP file per episode. Every camera frame is one message on the
camera image and joint states topics, and on each ground-truth topic (bowl box, spoon tip,
food state) the recording carries, all with the same log time and publish time: the exact
simulation time of the frame, `log_time_start_ns + round(frame_index * 1e9 / camera_hz)`
(`frame_log_time_ns`). The camera calibration is repeated at a low rate. Which topics are
required and how each is encoded is the table in `collector.recording.codecs`. Episode facts
are MCAP metadata records named `METADATA_*`, every value a string.
"""

from __future__ import annotations

from pathlib import Path

JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
"""The six UR5e joints, in the order every joint vector uses (base to flange)."""
JOINT_COUNT: int = len(JOINT_NAMES)

DEFAULT_CAMERA_HZ: float = 30.0
"""Camera frames per second of time (simulated in simulation) unless a station says otherwise."""
DEFAULT_CONTROL_HZ: float = 60.0
"""Joint-target updates per second unless a station says otherwise; a multiple of the camera's."""

STILL_START_S: float = 0.5
"""The still start a demonstration begins with: the arm at its start pose before it first
moves. The scripted expert waits this long (`ExpertConfig.still_s`) and the teleop page keeps
this much of the wait before the spoon first moves (`SessionConfig.lead_in_s`), so both kinds
of demo show the scene before the spoon enters it, in the same way."""
MIN_EPISODE_FRAMES: int = 6
"""The fewest frames a trim may keep. A training sample at frame t holds the joints of k
frames up to t and the m frames after it (k = 4, m = 2 by default in avil_model's
`NetworkConfig`, which the recording layer does not import): a shorter recording gives no
sample. A test checks the model's default k + m against it."""

# Scene-config keys (`collector.sim.SceneConfig` fields of the same names) that readers of a
# recording's `METADATA_SCENE_CONFIG` use to tell its conditions apart.
SCENE_KEY_BOWL = "bowl"
SCENE_KEY_FOOD = "food"
SCENE_KEY_POSITION = "position"
SCENE_KEY_DISTRACTORS = "distractors"
CONDITION_KEYS: tuple[str, ...] = (SCENE_KEY_BOWL, SCENE_KEY_FOOD, SCENE_KEY_POSITION)
"""The conditions an episode is filed under: bowl, food, position."""
SCENE_KEY_PLACED_BOWL_XY = "placed_bowl_xy_m"
"""Where the bowl's centre stood on the table, [x, y] metres in the robot base frame, after
the placement jitter: optional (a station that does not know it leaves it out)."""

FORMAT_VERSION: int = 1
"""The recording format this code writes. Bump it when the contract changes."""
READABLE_FORMAT_VERSIONS: frozenset[int] = frozenset({1})
"""Every format version the reader understands."""

# Topics, and the schema (protobuf full name) each one carries.
TOPIC_CAMERA_IMAGE = "/camera/image"
TOPIC_CAMERA_CALIBRATION = "/camera/calibration"
TOPIC_JOINT_STATES = "/robot/joint_states"
TOPIC_BOWL_BOX = "/ground_truth/bowl_box"
TOPIC_SPOON_TIP = "/ground_truth/spoon_tip"
TOPIC_FOOD_STATE = "/ground_truth/food_state"

SCHEMA_BY_TOPIC: dict[str, str] = {
    TOPIC_CAMERA_IMAGE: "foxglove.CompressedImage",
    TOPIC_CAMERA_CALIBRATION: "foxglove.CameraCalibration",
    TOPIC_JOINT_STATES: "foxglove.JointStates",
    TOPIC_BOWL_BOX: "foxglove.ImageAnnotations",
    TOPIC_SPOON_TIP: "foxglove.PoseInFrame",
    TOPIC_FOOD_STATE: "avil.FoodState",
}
CAMERA_FRAME_ID = "camera_optical"  # +x right, +y down, +z along the optical axis
WORLD_FRAME_ID = "world"  # origin at the robot base on the table top, +z up
IMAGE_FORMAT = "jpeg"
DISTORTION_MODEL = "plumb_bob"  # with all five coefficients zero: an ideal pinhole
BOWL_LABEL = "bowl"
ANNOTATION_LABEL_KEY = "label"  # PointsAnnotation metadata key holding the box's label

# Metadata records: name, then the keys it holds.
METADATA_RECORDING = "avil.recording"
KEY_FORMAT_VERSION = "format_version"
KEY_SOFTWARE_VERSION = "software_version"
KEY_OPERATOR = "operator"  # a person's name, or "expert:<name>" for a scripted expert
KEY_START_TIME_UTC = "start_time_utc"  # wall clock at the episode start, ISO 8601
KEY_LOG_TIME_START_NS = "log_time_start_ns"  # log time of frame index 0
# The ground-truth topics the recording declares, comma-separated in the codec table's order
# (empty for none): with the writer's fixed registration order they fix every schema and
# channel id (`codecs.recorded_codecs`), which lets recovery rebuild the channel definitions
# of a partial file whose first chunk is lost. Absent in files written before it was added.
KEY_GROUND_TRUTH_TOPICS = "ground_truth_topics"

METADATA_SCENE_CONFIG = "avil.scene_config"
"""`SceneConfig.to_dict()`: one key per top-level field, each value JSON text."""

METADATA_CAMERA = "avil.camera"
KEY_WIDTH_PX = "width_px"
KEY_HEIGHT_PX = "height_px"
KEY_FX_PX = "fx_px"
KEY_FY_PX = "fy_px"
KEY_CX_PX = "cx_px"
KEY_CY_PX = "cy_px"
KEY_FRAME_ID = "frame_id"

METADATA_RATES = "avil.rates"
KEY_CAMERA_HZ = "camera_hz"
KEY_CONTROL_HZ = "control_hz"

METADATA_OUTCOME = "avil.outcome"
"""Written at a clean close only: a file recovered from a partial one lacks it, one recovered
from a damaged recording keeps it (its frame count is then the writer's, lost frames included)."""
KEY_END_STATUS = "end_status"  # one of END_STATUSES
KEY_FRAME_COUNT = "frame_count"
# The writer's number of the file's first frame (a trimmed recording keeps its source's
# numbers); absent: 0.
KEY_FIRST_FRAME = "first_frame"
KEY_SCORE = "score"  # the automatic success score (1 / 0.7 / 0); absent when unknown
KEY_SCORE_OVERRIDE = "score_override"  # the operator's correction; absent when none
END_STATUS_COMPLETED = "completed"
END_STATUS_INTERRUPTED = "interrupted"
END_STATUSES: tuple[str, ...] = (END_STATUS_COMPLETED, END_STATUS_INTERRUPTED)

METADATA_RECOVERY = "avil.recovery"
"""Only in files rebuilt from a partial one by `collector.recording.recovery`."""
KEY_RECOVERED = "recovered"  # "true"
KEY_SOURCE_FILE = "source_file"  # the name of the partial or damaged file recovered from
KEY_RECOVERED_AT_UTC = "recovered_at_utc"  # ISO 8601
# The frames the recovery knows were written but could not keep (a damaged or cut-off chunk):
# those before its last recovered frame, and after it up to the writer's count when the file
# has one (a partial file's frames after a crash are not known). By frame index, as in
# `frame_index_at`; the ranges as `collector.recording.frame_ranges` writes them ("140-146,200").
KEY_FRAMES_LOST = "frames_lost"
KEY_LOST_FRAME_RANGES = "lost_frame_ranges"

METADATA_NAMES: tuple[str, ...] = (
    METADATA_RECORDING,
    METADATA_SCENE_CONFIG,
    METADATA_CAMERA,
    METADATA_RATES,
    METADATA_OUTCOME,
    METADATA_RECOVERY,
)
"""Every metadata record a recording may hold."""

# Files.
RECORDING_SUFFIX = ".mcap"
PARTIAL_SUFFIX = ".partial.mcap"  # an episode still being written, or left by a crash
RECOVERY_TEMP_SUFFIX = ".recovering.tmp"  # a recovered file not yet complete
TRIM_TEMP_SUFFIX = ".trimming.tmp"  # a trimmed copy not yet complete (`collector.recording.trim`)
BROKEN_SUFFIX = ".mcap.broken"  # a damaged recording, kept as it was once recovered
DEFAULT_RECORDINGS_DIR = Path("recordings")
CHUNK_SIZE_BYTES = 64 * 1024  # a kill -9 loses at most the chunk being filled


def recording_path(folder: Path, name: str) -> Path:
    """The finished recording file of episode `name` in `folder`."""
    return folder / f"{name}{RECORDING_SUFFIX}"


def partial_path(folder: Path, name: str) -> Path:
    """The file episode `name` is written to until it is closed cleanly."""
    return folder / f"{name}{PARTIAL_SUFFIX}"


def is_partial(path: Path) -> bool:
    return path.name.endswith(PARTIAL_SUFFIX)


def episode_name(path: Path) -> str:
    """The episode name of a recording or partial file: its name without the suffix."""
    suffix = PARTIAL_SUFFIX if is_partial(path) else RECORDING_SUFFIX
    if not path.name.endswith(suffix) or len(path.name) == len(suffix):
        raise ValueError(f"{path}: not a recording file name (expected <name>{suffix})")
    return path.name[: -len(suffix)]


def frame_log_time_ns(log_time_start_ns: int, frame_index: int, camera_hz: float) -> int:
    """The log time of camera frame `frame_index`: exact simulation time, never wall clock."""
    return log_time_start_ns + round(frame_index * 1e9 / camera_hz)


def frame_index_at(log_time_start_ns: int, log_time_ns: int, camera_hz: float) -> int:
    """The frame index whose exact log time is nearest `log_time_ns`: the inverse of
    `frame_log_time_ns`."""
    return round((log_time_ns - log_time_start_ns) * camera_hz / 1e9)
