"""The LeRobot dataset format v3.0 as this exporter writes it: paths, sizes and feature names.

Read from LeRobot's own source (`src/lerobot/datasets/utils.py`: the path templates and file
sizes; `feature_utils.py`: `create_empty_dataset_info`, the keys of `meta/info.json`;
`lerobot_dataset.py`: what the metadata of an episode holds; `utils/constants.py`: the five
index features every frame has), releases 0.4.4 to 0.6.1, which all write and read
`codebase_version` "v3.0". A dataset is a folder:

    meta/info.json                                  fps, features, counts, path templates
    meta/stats.json                                 per-feature statistics of the whole set
    meta/tasks.parquet                              one row per task, the task string its index
    meta/episodes/chunk-000/file-000.parquet        one row per episode: length, tasks, where
                                                    its frames and video lie, its statistics
    data/chunk-000/file-000.parquet                 one row per frame, episodes one after another
    videos/observation.images.camera/chunk-000/file-000.mp4
                                                    the camera frames of those episodes in order

A data or video file takes episodes until it reaches its size (`DATA_FILE_SIZE_MB`,
`VIDEO_FILE_SIZE_MB`); a chunk folder holds `CHUNK_SIZE` files.
"""

from __future__ import annotations

from collector.recording import contract

CODEBASE_VERSION = "v3.0"
ROBOT_TYPE = "ur5e"  # the arm whose joints `contract.JOINT_NAMES` names

INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
CHUNK_FILE_PATTERN = "chunk-{chunk_index:03d}/file-{file_index:03d}"
EPISODES_PATH = "meta/episodes/" + CHUNK_FILE_PATTERN + ".parquet"
DATA_PATH = "data/" + CHUNK_FILE_PATTERN + ".parquet"
VIDEO_FOLDER_PATTERN = "videos/{video_key}/"
VIDEO_PATH = VIDEO_FOLDER_PATTERN + CHUNK_FILE_PATTERN + ".mp4"

CHUNK_SIZE = 1000  # files per chunk folder
DATA_FILE_SIZE_MB = 100  # a data file takes no new episode past this size
VIDEO_FILE_SIZE_MB = 200  # nor a video file past this one

STATE_KEY = "observation.state"
ACTION_KEY = "action"
CAMERA_KEY = "observation.images.camera"

INDEX_FEATURES: dict[str, dict[str, object]] = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": {"dtype": "int64", "shape": [1], "names": None},
    "episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "index": {"dtype": "int64", "shape": [1], "names": None},
    "task_index": {"dtype": "int64", "shape": [1], "names": None},
}
"""The features LeRobot adds to every dataset: the frame's time in its episode (s), its index
in the episode, the episode's index, its index in the dataset, and its task's index."""

QUANTILES: tuple[float, ...] = (0.01, 0.10, 0.50, 0.90, 0.99)
"""The quantiles LeRobot's statistics carry, as `q01` ... `q99`."""


def joint_feature() -> dict[str, object]:
    """The feature entry of `observation.state` and `action`: six float32 joint angles (rad)."""
    return {
        "dtype": "float32",
        "shape": [contract.JOINT_COUNT],
        "names": list(contract.JOINT_NAMES),
    }


def video_file_template(video_key: str) -> str:
    """`VIDEO_PATH` for one video feature: a template with {chunk_index} and {file_index}."""
    return VIDEO_FOLDER_PATTERN.format(video_key=video_key) + CHUNK_FILE_PATTERN + ".mp4"


def quantile_key(quantile: float) -> str:
    """`q01` for 0.01: the name LeRobot gives a quantile in its statistics."""
    return f"q{round(quantile * 100):02d}"


def video_columns(key: str) -> tuple[str, str, str, str]:
    """The episode metadata columns saying where a video feature's frames of an episode lie:
    chunk and file index of the MP4, and its first and end time in that file (s)."""
    prefix = f"videos/{key}/"
    return (
        prefix + "chunk_index",
        prefix + "file_index",
        prefix + "from_timestamp",
        prefix + "to_timestamp",
    )
