"""The LeRobot export's video codec against LeRobot's default: encode rate, size and error.

    .venv/bin/python bench/bench_export_codecs.py FOLDER [--frames 600]

Decodes the first `--frames` frames of FOLDER's recordings (JPEG, as the export does), then
encodes them with PyAV into MP4 as H.264 (the export's settings, `collector.lerobot.video`)
and as AV1 with LeRobot's default settings (libsvtav1, yuv420p, g=2, CRF 30, preset 12),
decodes each back and compares it with the frames it was made from. Prints, per codec,
frames encoded per second, bytes per frame and the mean absolute error (of 255 levels).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from fractions import Fraction
from pathlib import Path

import av
import numpy as np

from collector.lerobot import video
from collector.recording import contract
from collector.recording.reader import open_recording

FPS = round(contract.DEFAULT_CAMERA_HZ)
CODECS = {
    "h264 (export)": (
        video.VIDEO_CODEC,
        {
            "g": str(video.KEY_FRAME_INTERVAL_FRAMES),
            "crf": str(video.CONSTANT_RATE_FACTOR),
            "preset": video.ENCODER_PRESET,
        },
    ),
    "av1 (LeRobot's default)": ("libsvtav1", {"g": "2", "crf": "30", "preset": "12"}),
}


def recorded_frames(folder: Path, count: int) -> list[np.ndarray]:
    frames: list[np.ndarray] = []
    for path in sorted(folder.glob(f"*{contract.RECORDING_SUFFIX}")):
        with open_recording(path) as recording:
            for frame in recording.iter_frames():
                frames.append(frame.rgb())
                if len(frames) == count:
                    return frames
    return frames


def encode(frames: list[np.ndarray], codec: str, options: dict[str, str], path: Path) -> float:
    """Encode `frames` into `path`; the wall time (s)."""
    start_s = time.perf_counter()
    with av.open(str(path), "w") as container:
        stream = container.add_stream(codec, rate=FPS, options=options)
        stream.height, stream.width = frames[0].shape[:2]
        stream.pix_fmt = video.PIXEL_FORMAT
        stream.codec_context.time_base = Fraction(1, FPS)
        for index, rgb in enumerate(frames):
            frame = av.VideoFrame.from_ndarray(rgb, format="rgb24")
            frame.pts = index
            container.mux(stream.encode(frame))
        container.mux(stream.encode(None))
    return time.perf_counter() - start_s


def mean_abs_error(frames: list[np.ndarray], path: Path) -> float:
    with av.open(str(path)) as container:
        decoded = [frame.to_ndarray(format="rgb24") for frame in container.decode(video=0)]
    assert len(decoded) == len(frames)
    return float(
        np.mean(
            [
                np.abs(a.astype(int) - b.astype(int)).mean()
                for a, b in zip(decoded, frames, strict=True)
            ]
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a recordings folder")
    parser.add_argument("--frames", type=int, default=600, help="frames to encode")
    arguments = parser.parse_args()
    frames = recorded_frames(arguments.folder, arguments.frames)
    height, width = frames[0].shape[:2]
    print(f"{len(frames)} frames of {width}x{height} from {arguments.folder}")
    lines = []
    with tempfile.TemporaryDirectory() as scratch:
        for name, (codec, options) in CODECS.items():
            path = Path(scratch) / f"{codec}.mp4"
            elapsed_s = encode(frames, codec, options, path)
            lines.append(
                f"{name}: {len(frames) / elapsed_s:.0f} frames/s, "
                f"{path.stat().st_size / len(frames) / 1024:.2f} KiB/frame, "
                f"mean abs error {mean_abs_error(frames, path):.2f}"
            )
    print("; ".join(lines))


if __name__ == "__main__":
    main()
