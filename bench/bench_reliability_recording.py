"""Recording reliability: what the reader, recovery and the catalog make of damaged input.

    .venv/bin/python bench/bench_reliability_recording.py [--inputs 60] [--seconds 5]

Writes a `--seconds` long 30 Hz 320x240 episode with the real writer, keeping the partial
file it had written two thirds of the way through as a crash would leave it, then damages
copies of both at random (seeded): truncations, byte flips (1 to 4 bytes) and chunk drops
(1 to 3 chunks). Each damaged file is opened and read frame by frame, then recovered; an
input is refused when recovery raises RecordingError, a traceback when anything raises
another exception. Frames salvaged are recovered frames among the intact frames present:
those whose every message lies in a chunk the damage did not touch (counted from the
undamaged file's layout, read with the mcap library). The bad-entries class lists a folder
of good recordings beside links out of it and to nothing, link loops, over-long names, a
folder, a FIFO and a name that is not UTF-8. Last, the chunk CRC check that `list` and
`show` run is timed on a 60 s recording.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from recording_bench_episode import synthetic_frames
from recording_bench_episode import write_episode as write_bench_episode

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' recording layout

from collector.recording.catalog import list_recordings
from collector.recording.reader import open_recording
from collector.recording.recovery import recover_damaged, recover_partial
from collector.recording.types import RecordingError
from collector.recording.writer import EpisodeWriter
from tests.recording_helpers import (
    RecordingLayout,
    camera,
    flipped,
    frame_values,
    recording_layout,
    without_chunks,
    writer_config,
)

WIDTH_PX, HEIGHT_PX = 320, 240
CAMERA_HZ = 30.0


@dataclass(frozen=True)
class Source:
    data: bytes
    layout: RecordingLayout
    partial: bool


@dataclass
class Tally:
    """What one class of damage came to."""

    inputs: int = 0
    refused: int = 0
    tracebacks: int = 0
    intact_frames: int = 0
    salvaged_frames: int = 0

    def row(self, name: str) -> str:
        share = self.salvaged_frames / self.intact_frames if self.intact_frames else 1.0
        return (
            f"{name:<13} {self.inputs:>6} {self.refused:>7} {self.tracebacks:>10} "
            f"{self.salvaged_frames:>8} / {self.intact_frames:<8} {share:>7.1%}"
        )


def write_sources(folder: Path, frame_count: int) -> list[Source]:
    frames = synthetic_frames(WIDTH_PX, HEIGHT_PX)
    partial_at = frame_count * 2 // 3
    with EpisodeWriter(writer_config(folder, camera=camera(WIDTH_PX, HEIGHT_PX))) as writer:
        for index in range(frame_count):
            writer.write_frame(index, rgb=frames[index % len(frames)], **frame_values(index))
            if index + 1 == partial_at:
                partial = writer.partial_path.read_bytes()
        finished = writer.close().read_bytes()
    return [
        Source(partial, recording_layout(partial, partial_at), partial=True),
        Source(finished, recording_layout(finished, frame_count), partial=False),
    ]


def truncate(source: Source, rng: np.random.Generator) -> tuple[bytes, set[int]]:
    cut = int(rng.integers(0, len(source.data)))
    return source.data[:cut], source.layout.chunks_within(cut)


def flip(source: Source, rng: np.random.Generator) -> tuple[bytes, set[int]]:
    offsets = rng.choice(len(source.data), size=int(rng.integers(1, 5)), replace=False)
    flips = [(int(offset), int(rng.integers(1, 256))) for offset in offsets]
    untouched = set(range(len(source.layout.chunks))) - source.layout.chunks_touching(
        [offset for offset, _ in flips]
    )
    return flipped(source.data, flips), untouched


def drop_chunks(source: Source, rng: np.random.Generator) -> tuple[bytes, set[int]]:
    chunk_count = len(source.layout.chunks)
    count = int(rng.integers(1, min(3, chunk_count) + 1))
    dropped = {int(n) for n in rng.choice(chunk_count, size=count, replace=False)}
    kept = set(range(chunk_count)) - dropped
    return without_chunks(source.data, source.layout, dropped), kept


def try_damage(
    sources: list[Source],
    damage: Callable[[Source, np.random.Generator], tuple[bytes, set[int]]],
    inputs: int,
    rng: np.random.Generator,
) -> Tally:
    tally = Tally()
    for number in range(inputs):
        source = sources[number % len(sources)]
        data, untouched = damage(source, rng)
        intact = source.layout.frames_in(untouched)
        tally.inputs += 1
        tally.intact_frames += len(intact)
        with tempfile.TemporaryDirectory() as folder:
            name = "episode.partial.mcap" if source.partial else "episode.mcap"
            path = Path(folder) / name
            path.write_bytes(data)
            try:
                read_everything(path)
                recovered = recover(path, source.partial)
            except RecordingError:
                tally.refused += 1
            except Exception:  # counting tracebacks is the point
                tally.tracebacks += 1
            else:
                tally.salvaged_frames += len(intact & recovered)
    return tally


def read_everything(path: Path) -> None:
    """Open and read every frame; a refusal to read is expected, only tracebacks count."""
    try:
        with open_recording(path) as recording:
            recording.check_chunks()
            for index in range(len(recording)):
                with contextlib.suppress(RecordingError):
                    recording.frame(index)
    except RecordingError:
        pass


def recover(path: Path, partial: bool) -> set[int]:
    """The frame numbers of the recovered file."""
    result = (recover_partial if partial else recover_damaged)(path)
    with open_recording(result.recording_path) as recording:
        return {recording.frame_number(index) for index in range(len(recording))}


def try_bad_entries(good: bytes, rounds: int) -> Tally:
    """List folders that hold two good recordings beside one entry of every bad kind."""
    tally = Tally()
    bad_kinds = 7
    for _ in range(rounds):
        with tempfile.TemporaryDirectory() as name:
            folder = Path(name)
            (folder / "a.mcap").write_bytes(good)
            (folder / "b.mcap").write_bytes(good)
            (folder / "outside.mcap").symlink_to(Path(__file__))
            (folder / "dangling.mcap").symlink_to(folder / "nowhere.mcap")
            (folder / "loop.mcap").symlink_to(folder / "loop.mcap")
            (folder / "long.mcap").symlink_to(folder / ("n" * 300 + ".mcap"))
            (folder / "x.mcap").mkdir()
            os.mkfifo(folder / "fifo.mcap")
            (folder / os.fsdecode(b"caf\xe9.mcap")).write_bytes(good)
            tally.inputs += bad_kinds
            tally.intact_frames += 2 * recording_frames(folder / "a.mcap")
            try:
                listings = list_recordings(folder)
            except Exception:  # counting tracebacks is the point
                tally.tracebacks += bad_kinds
                continue
            tally.refused += sum(listing.problem is not None for listing in listings)
            tally.salvaged_frames += sum(
                listing.frame_count for listing in listings if listing.problem is None
            )
    return tally


def recording_frames(path: Path) -> int:
    with open_recording(path) as recording:
        return len(recording)


def time_chunk_check(folder: Path) -> str:
    """The chunk CRC check of a 60 s 320x240 recording, best of five (the file cached)."""
    write_bench_episode(folder, "long", WIDTH_PX, HEIGHT_PX, round(60 * CAMERA_HZ))
    path = folder / "long.mcap"
    open_ms, check_ms = [], []
    for _ in range(5):
        start_s = time.perf_counter()
        with open_recording(path) as recording:
            open_ms.append((time.perf_counter() - start_s) * 1e3)
            start_s = time.perf_counter()
            check = recording.check_chunks()
            check_ms.append((time.perf_counter() - start_s) * 1e3)
    size_mib = path.stat().st_size / 2**20
    return (
        f"chunk CRC check of a 60 s recording ({size_mib:.1f} MiB, {check.chunk_count} chunks): "
        f"{min(check_ms):.1f} ms, beside {min(open_ms):.1f} ms to open it"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--inputs", type=int, default=60, help="damaged files per class")
    parser.add_argument("--seconds", type=float, default=5.0, help="episode length")
    arguments = parser.parse_args()
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as folder:
        sources = write_sources(Path(folder), round(arguments.seconds * CAMERA_HZ))
        tallies = {
            "truncation": try_damage(sources, truncate, arguments.inputs, rng),
            "byte flips": try_damage(sources, flip, arguments.inputs, rng),
            "chunk drops": try_damage(sources, drop_chunks, arguments.inputs, rng),
            "bad entries": try_bad_entries(sources[1].data, max(1, arguments.inputs // 7)),
        }
        crc_line = time_chunk_check(Path(folder))
    header = f"{'damage':<13} {'inputs':>6} {'refused':>7} {'tracebacks':>10}"
    print(f"{header} {'salvaged / intact frames':>28}")
    for name, tally in tallies.items():
        print(tally.row(name))
    print("(bad entries: entries tried, entries listed unreadable; frames of the good recordings)")
    print(crc_line)
    damaged = [tallies[name] for name in ("truncation", "byte flips", "chunk drops")]
    salvaged = sum(tally.salvaged_frames for tally in damaged)
    intact = sum(tally.intact_frames for tally in damaged)
    tracebacks = sum(tally.tracebacks for tally in tallies.values())
    inputs = sum(tally.inputs for tally in tallies.values())
    print(
        f"frames salvaged from damaged files: {salvaged} of {intact} intact "
        f"({salvaged / intact:.1%}); {tracebacks} tracebacks in {inputs} inputs"
    )


if __name__ == "__main__":
    main()
