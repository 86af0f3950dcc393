"""`export_lerobot`: recordings as one LeRobot dataset (format v3.0), written whole or not at all.

Each recording the filter keeps becomes one episode, in file-name order, frame for frame: the
camera frames go to the MP4 stream (`collector.lerobot.video`), and each frame is one row of
the data Parquet files with

- `observation.state`: the frame's six joint positions (rad, float32, `contract.JOINT_NAMES`
  order);
- `action`: the next frame's joint positions, and the last frame's own on the last frame. A
  recording holds the measured joint positions at each camera frame and no commanded targets
  (the servos' set points are not recorded), so the next measured position is the target the
  policy must reach by the next frame: what the AVIL network predicts, and what a position-
  controlled arm is sent. The episode ends holding still, so the last frame's action is to stay;
- `timestamp`: the frame's log time minus the episode's first (s), copied, never resampled;
- `frame_index`, `episode_index`, `index` (in the dataset) and `task_index`.

The episode's task is its condition (`SourceEpisode.task`); its metadata row keeps the
recording's name, bowl, food, position, distractors, score and scene config as `avil/...`
columns beside LeRobot's own. The dataset is written into a temporary folder beside the
output and renamed onto it at the end, so a failure or Ctrl-C leaves no half-written dataset;
an existing output is replaced only when asked, and only if it is a dataset or empty.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from tqdm import tqdm

from collector.lerobot import layout
from collector.lerobot.chunked_files import ChunkedFiles
from collector.lerobot.errors import ExportError
from collector.lerobot.selection import EpisodeFilter, SourceEpisode, select_episodes
from collector.lerobot.stats import ImageHistogram, Stats, as_json, vector_stats
from collector.lerobot.video import VideoSpan, VideoWriter, video_info
from collector.recording import contract
from collector.recording.durable_files import fsync_path
from collector.recording.reader import open_recording

_MIB = 2**20
FRAME_SCHEMA = pa.schema(
    [
        (layout.STATE_KEY, pa.list_(pa.float32(), contract.JOINT_COUNT)),
        (layout.ACTION_KEY, pa.list_(pa.float32(), contract.JOINT_COUNT)),
        ("timestamp", pa.float32()),
        ("frame_index", pa.int64()),
        ("episode_index", pa.int64()),
        ("index", pa.int64()),
        ("task_index", pa.int64()),
    ]
)
"""The columns of the data files: the Arrow types `datasets` gives LeRobot's features."""


@dataclass(frozen=True)
class ExportConfig:
    recordings: Path  # the recordings folder
    output: Path  # the dataset folder to write
    episode_filter: EpisodeFilter = field(default_factory=EpisodeFilter)
    overwrite: bool = False  # replace an existing dataset (or empty folder) at `output`


@dataclass(frozen=True)
class ExportResult:
    output: Path
    episodes: int
    frames: int
    tasks: tuple[str, ...]


def export_lerobot(config: ExportConfig, progress: bool = True) -> ExportResult:
    """Write the dataset; ExportError (one line) for bad input, before anything is written."""
    output = config.output
    _check_output(output, config.overwrite)
    episodes = select_episodes(config.recordings, config.episode_filter, progress)
    output.parent.mkdir(parents=True, exist_ok=True)
    temporary = Path(
        tempfile.mkdtemp(prefix=f".{output.name}.", suffix=".partial", dir=output.parent)
    )
    try:
        frames, tasks = _write_dataset(temporary, episodes, progress)
        _replace(temporary, output)
    except BaseException:
        shutil.rmtree(temporary, ignore_errors=True)
        raise
    return ExportResult(output, len(episodes), frames, tasks)


def _check_output(output: Path, overwrite: bool) -> None:
    if not output.exists() and not output.is_symlink():
        return
    if not overwrite:
        raise ExportError(f"{output}: exists (--overwrite replaces it)")
    is_dataset = (output / layout.INFO_PATH).is_file()
    if output.is_symlink() or not output.is_dir() or not (is_dataset or not any(output.iterdir())):
        raise ExportError(
            f"{output}: not a LeRobot dataset; --overwrite replaces only a dataset or an empty "
            "folder"
        )


def _replace(temporary: Path, output: Path) -> None:
    """Rename the finished dataset onto `output`, moving an old one aside first."""
    old = None
    if output.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{output.name}.", suffix=".old", dir=output.parent))
        os.replace(output, old / output.name)
    os.replace(temporary, output)
    fsync_path(output.parent)
    if old is not None:
        shutil.rmtree(old)


def _write_dataset(
    root: Path, episodes: list[SourceEpisode], progress: bool
) -> tuple[int, tuple[str, ...]]:
    """Every file of the dataset into `root`; returns the frame count and the tasks."""
    fps = round(episodes[0].camera_hz)
    camera = episodes[0].camera
    tasks = tuple(dict.fromkeys(episode.task for episode in episodes))
    data = _DataFiles(ChunkedFiles(root, layout.DATA_PATH, layout.DATA_FILE_SIZE_MB * _MIB))
    video = VideoWriter(
        ChunkedFiles(
            root,
            layout.video_file_template(layout.CAMERA_KEY),
            layout.VIDEO_FILE_SIZE_MB * _MIB,
        ),
        fps,
        camera.width_px,
        camera.height_px,
    )
    rows: list[dict[str, Any]] = []
    columns: list[dict[str, np.ndarray]] = []
    images = ImageHistogram()
    total = sum(episode.frame_count for episode in episodes)
    first_index = 0  # the dataset index of the episode's first frame
    with tqdm(total=total, desc="export-lerobot", unit="frame", disable=not progress) as bar:
        try:
            for episode_index, episode in enumerate(episodes):
                episode_columns, histogram = _read_episode(episode, video, bar)
                episode_columns.update(
                    _index_columns(
                        episode.frame_count, episode_index, first_index, tasks.index(episode.task)
                    )
                )
                chunk_file = data.write(_frame_table(episode_columns))
                span = video.finish_episode()
                episode_stats = {
                    **{name: vector_stats(values) for name, values in episode_columns.items()},
                    layout.CAMERA_KEY: histogram.stats(),
                }
                rows.append(
                    _episode_row(
                        episode, episode_index, first_index, chunk_file, span, episode_stats
                    )
                )
                columns.append(episode_columns)
                images = images.merged(histogram)
                first_index += episode.frame_count
        finally:
            data.close()
            video.close()
    _write_metadata(root, episodes, rows, columns, images, tasks, fps, video.first_file)
    return first_index, tasks


def _read_episode(
    episode: SourceEpisode, video: VideoWriter, bar: tqdm
) -> tuple[dict[str, np.ndarray], ImageHistogram]:
    """The episode's state, action and timestamp columns, its frames encoded into `video`."""
    positions_rad = np.empty((episode.frame_count, contract.JOINT_COUNT), dtype=np.float64)
    times_ns = np.empty(episode.frame_count, dtype=np.int64)
    histogram = ImageHistogram()
    read = 0
    with open_recording(episode.path) as recording:
        for frame in recording.iter_frames():
            rgb = frame.rgb()
            video.add(rgb)
            histogram.add(rgb)
            positions_rad[frame.index] = frame.joint_positions_rad
            times_ns[frame.index] = frame.timestamp_ns
            read += 1
            bar.update()
    if read != episode.frame_count:
        raise ExportError(f"{episode.path}: {read} frames read of {episode.frame_count}")
    next_positions_rad = np.concatenate([positions_rad[1:], positions_rad[-1:]])
    return {
        layout.STATE_KEY: positions_rad.astype(np.float32),
        layout.ACTION_KEY: next_positions_rad.astype(np.float32),
        "timestamp": ((times_ns - times_ns[0]) / 1e9).astype(np.float32),
    }, histogram


def _index_columns(
    frames: int, episode_index: int, first_index: int, task_index: int
) -> dict[str, np.ndarray]:
    return {
        "frame_index": np.arange(frames, dtype=np.int64),
        "episode_index": np.full(frames, episode_index, dtype=np.int64),
        "index": np.arange(first_index, first_index + frames, dtype=np.int64),
        "task_index": np.full(frames, task_index, dtype=np.int64),
    }


def _frame_table(columns: dict[str, np.ndarray]) -> pa.Table:
    arrays = []
    for column in FRAME_SCHEMA:
        values = columns[column.name]
        if pa.types.is_fixed_size_list(column.type):
            arrays.append(
                pa.FixedSizeListArray.from_arrays(pa.array(values.ravel()), column.type.list_size)
            )
        else:
            arrays.append(pa.array(values, type=column.type))
    return pa.Table.from_arrays(arrays, schema=FRAME_SCHEMA)


def _episode_row(
    episode: SourceEpisode,
    episode_index: int,
    first_index: int,
    chunk_file: tuple[int, int],
    span: VideoSpan,
    episode_stats: dict[str, Stats],
) -> dict[str, Any]:
    """One row of the episode metadata: LeRobot's columns, then the recording's own."""
    video_chunk, video_file, video_from, video_to = layout.video_columns(layout.CAMERA_KEY)
    return {
        "episode_index": episode_index,
        "tasks": [episode.task],
        "length": episode.frame_count,
        "data/chunk_index": chunk_file[0],
        "data/file_index": chunk_file[1],
        "dataset_from_index": first_index,
        "dataset_to_index": first_index + episode.frame_count,
        video_chunk: span.chunk_index,
        video_file: span.file_index,
        video_from: span.from_timestamp_s,
        video_to: span.to_timestamp_s,
        **{
            f"stats/{feature}/{name}": value.tolist()
            for feature, values in episode_stats.items()
            for name, value in values.items()
        },
        "meta/episodes/chunk_index": 0,
        "meta/episodes/file_index": 0,
        "avil/recording": episode.path.name,
        "avil/bowl": episode.bowl,
        "avil/food": episode.food,
        "avil/position": episode.position,
        "avil/distractors": episode.distractors,
        "avil/score": episode.score,
        "avil/scene_config": json.dumps(episode.scene_config, sort_keys=True),
    }


def _write_metadata(
    root: Path,
    episodes: list[SourceEpisode],
    rows: list[dict[str, Any]],
    columns: list[dict[str, np.ndarray]],
    images: ImageHistogram,
    tasks: tuple[str, ...],
    fps: int,
    first_video: Path,
) -> None:
    """info.json, stats.json, the tasks and the episode metadata (one file: at a few KiB an
    episode it holds tens of thousands before LeRobot's file size)."""
    camera = episodes[0].camera
    frames = sum(episode.frame_count for episode in episodes)
    info = {
        "codebase_version": layout.CODEBASE_VERSION,
        "robot_type": layout.ROBOT_TYPE,
        "total_episodes": len(episodes),
        "total_frames": frames,
        "total_tasks": len(tasks),
        "chunks_size": layout.CHUNK_SIZE,
        "data_files_size_in_mb": layout.DATA_FILE_SIZE_MB,
        "video_files_size_in_mb": layout.VIDEO_FILE_SIZE_MB,
        "fps": fps,
        "splits": {"train": f"0:{len(episodes)}"},
        "data_path": layout.DATA_PATH,
        "video_path": layout.VIDEO_PATH,
        "features": {
            layout.STATE_KEY: layout.joint_feature(),
            layout.ACTION_KEY: layout.joint_feature(),
            layout.CAMERA_KEY: {
                "dtype": "video",
                "shape": [camera.height_px, camera.width_px, 3],
                "names": ["height", "width", "channels"],
                "info": video_info(first_video),
            },
            **layout.INDEX_FEATURES,
        },
    }
    _write_json(root / layout.INFO_PATH, info)
    dataset_stats = {
        name: vector_stats(np.concatenate([c[name] for c in columns])) for name in columns[0]
    }
    dataset_stats[layout.CAMERA_KEY] = images.stats()
    _write_json(root / layout.STATS_PATH, as_json(dataset_stats))
    task_table = pd.DataFrame(
        {"task_index": np.arange(len(tasks), dtype=np.int64)}, index=pd.Index(tasks, name="task")
    )
    pq.write_table(pa.Table.from_pandas(task_table), root / layout.TASKS_PATH)
    episode_table = pa.Table.from_pylist(rows)
    scores = episode_table.schema.get_field_index("avil/score")
    episode_table = episode_table.set_column(
        scores, "avil/score", pa.array([row["avil/score"] for row in rows], type=pa.float64())
    )
    path = root / layout.EPISODES_PATH.format(chunk_index=0, file_index=0)
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(episode_table, path, compression="snappy")


def _write_json(path: Path, values: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(values, indent=4, ensure_ascii=False) + "\n")


class _DataFiles:
    """Frame tables into chunked Parquet files, one row group per episode."""

    def __init__(self, files: ChunkedFiles) -> None:
        self._files = files
        self._writer: pq.ParquetWriter | None = None
        self._path: Path | None = None

    def write(self, table: pa.Table) -> tuple[int, int]:
        """Append one episode's table; returns the (chunk, file) index it went into."""
        if self._writer is None:
            self._path = self._files.path
            self._writer = pq.ParquetWriter(self._path, FRAME_SCHEMA, compression="snappy")
        self._writer.write_table(table, row_group_size=max(1, table.num_rows))
        where = (self._files.chunk_index, self._files.file_index)
        if self._files.is_full(os.path.getsize(self._path)):
            self.close()
            self._files.advance()
        return where

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
