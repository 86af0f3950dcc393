"""The camera stream of a LeRobot dataset: consecutive episodes into chunked MP4 files (PyAV).

The codec is H.264 (libx264), 4:2:0 chroma (`yuv420p`), a key frame every 2 frames and
constant quality CRF 23. LeRobot decodes its videos with torchcodec or PyAV, both FFmpeg,
and lists `h264` among the codecs it writes itself (`VALID_VIDEO_CODECS` in its
`video_utils.py`); its default is AV1 (libsvtav1), which PyAV here encodes too. H.264 is
chosen because every FFmpeg build decodes it with its own decoder, where AV1 needs libdav1d
or libaom compiled into the FFmpeg that torchcodec or PyAV loads; on rendered scene frames it
also makes smaller files than LeRobot's AV1 settings at the same error
(`bench/bench_export_codecs.py`, decision 027). The key-frame interval is LeRobot's (`g=2`): a
random frame decodes from at most one frame before it, which is what a training loader does
with every sample. CRF 23 is x264's own default quality.

Every frame gets the presentation time of its position in the file at the dataset's fps, so
frame k of an episode that starts at file frame k0 is shown at exactly (k0 + k) / fps; the
episode's `from_timestamp` is k0 / fps. Frames are encoded as they come: none is dropped,
duplicated or retimed.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import av
import numpy as np

from collector.lerobot.chunked_files import ChunkedFiles

VIDEO_CODEC = "libx264"
PIXEL_FORMAT = "yuv420p"
KEY_FRAME_INTERVAL_FRAMES = 2
CONSTANT_RATE_FACTOR = 23
ENCODER_PRESET = "fast"  # x264's speed/size trade-off, one step faster than its default


@dataclass(frozen=True)
class VideoSpan:
    """Where one episode's frames lie: the file, and their first and end time in it (s)."""

    chunk_index: int
    file_index: int
    from_timestamp_s: float
    to_timestamp_s: float  # the first frame's time plus the episode's frames / fps


class VideoWriter:
    """Encodes frames into `files`, episode after episode; `close` when done."""

    def __init__(self, files: ChunkedFiles, fps: int, width_px: int, height_px: int) -> None:
        if width_px % 2 or height_px % 2:
            raise ValueError(
                f"the camera is {width_px}x{height_px} px: {PIXEL_FORMAT} video needs an even "
                "width and height"
            )
        self._files = files
        self._fps = fps
        self._width_px, self._height_px = width_px, height_px
        self._container: Any = None
        self._stream: Any = None
        self._path: Path | None = None
        self._frames_in_file = 0
        self._episode_first_frame = 0

    @property
    def first_file(self) -> Path:
        """The first video file: where the stream's properties are read from."""
        return self._files.root / self._files.template.format(chunk_index=0, file_index=0)

    def add(self, rgb: np.ndarray) -> None:
        """Encode the next frame of the current episode (HxWx3 uint8 RGB)."""
        if self._container is None:
            self._open()
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")
        frame.pts = self._frames_in_file
        self._container.mux(self._stream.encode(frame))
        self._frames_in_file += 1

    def finish_episode(self) -> VideoSpan:
        """The span of the episode whose frames were added since the last call; the file is
        closed and the next one started when it reached its size."""
        span = VideoSpan(
            self._files.chunk_index,
            self._files.file_index,
            self._episode_first_frame / self._fps,
            self._frames_in_file / self._fps,
        )
        self._episode_first_frame = self._frames_in_file
        if self._path is not None and self._files.is_full(os.path.getsize(self._path)):
            self._close_file()
            self._files.advance()
        return span

    def close(self) -> None:
        if self._container is not None:
            self._close_file()

    def _open(self) -> None:
        self._path = self._files.path
        self._container = av.open(str(self._path), mode="w")
        stream = self._container.add_stream(
            VIDEO_CODEC,
            rate=self._fps,
            options={
                "g": str(KEY_FRAME_INTERVAL_FRAMES),
                "crf": str(CONSTANT_RATE_FACTOR),
                "preset": ENCODER_PRESET,
            },
        )
        stream.width, stream.height = self._width_px, self._height_px
        stream.pix_fmt = PIXEL_FORMAT
        stream.codec_context.time_base = Fraction(1, self._fps)
        self._stream = stream
        self._frames_in_file = 0
        self._episode_first_frame = 0

    def _close_file(self) -> None:
        self._container.mux(self._stream.encode(None))
        self._container.close()
        self._container = self._stream = self._path = None


def video_info(path: Path) -> dict[str, Any]:
    """The `info` entry of a video feature in `meta/info.json`, read from the file's stream
    as LeRobot reads it (`get_video_info` in its `video_utils.py`)."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        has_audio = bool(container.streams.audio)
        return {
            "video.height": stream.height,
            "video.width": stream.width,
            "video.codec": stream.codec_context.codec.canonical_name,
            "video.pix_fmt": stream.pix_fmt,
            "video.is_depth_map": False,
            "video.fps": int(stream.base_rate),
            "video.channels": 3,
            "has_audio": has_audio,
        }
