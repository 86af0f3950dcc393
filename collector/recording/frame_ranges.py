"""Runs of frame indices, as recovery reports the frames it lost: `140-146,200`.

A frame index is the writer's `frame_index`, which a frame's exact log time gives back
(`contract.frame_index_at`); ranges are inclusive, sorted and disjoint.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class FrameRange:
    """Frames `first` to `last`, both included."""

    first: int
    last: int

    def __post_init__(self) -> None:
        if not 0 <= self.first <= self.last:
            raise ValueError(f"frame range {self.first}-{self.last} is not 0 <= first <= last")

    def __len__(self) -> int:
        return self.last - self.first + 1

    def __contains__(self, frame_index: object) -> bool:
        return isinstance(frame_index, int) and self.first <= frame_index <= self.last

    def __str__(self) -> str:
        return str(self.first) if self.first == self.last else f"{self.first}-{self.last}"


def ranges_of(frame_indices: Iterable[int]) -> tuple[FrameRange, ...]:
    """The runs of consecutive indices among `frame_indices` (any order, repeats ignored)."""
    ranges: list[FrameRange] = []
    for index in sorted(set(frame_indices)):
        if ranges and index == ranges[-1].last + 1:
            ranges[-1] = FrameRange(ranges[-1].first, index)
        else:
            ranges.append(FrameRange(index, index))
    return tuple(ranges)


def missing_ranges(kept: Iterable[int], frame_count: int, first: int = 0) -> tuple[FrameRange, ...]:
    """The runs of indices in first..frame_count-1 that are not in `kept`: the gaps between
    the kept ones, so the time is in the number of kept frames, whatever `frame_count` says."""
    ranges: list[FrameRange] = []
    next_expected = first
    for index in sorted(set(kept)):
        if index >= frame_count:
            break
        if index > next_expected:
            ranges.append(FrameRange(next_expected, index - 1))
        next_expected = index + 1
    if next_expected < frame_count:
        ranges.append(FrameRange(next_expected, frame_count - 1))
    return tuple(ranges)


def format_ranges(ranges: Iterable[FrameRange]) -> str:
    """`140-146,200`; the empty string for no range."""
    return ",".join(str(frame_range) for frame_range in ranges)


def parse_ranges(text: str) -> tuple[FrameRange, ...]:
    """The inverse of `format_ranges`; a ValueError when `text` is not sorted disjoint
    ranges."""
    ranges: list[FrameRange] = []
    for part in text.split(",") if text else []:
        first, dash, last = part.partition("-")
        frame_range = FrameRange(_index(first, text), _index(last if dash else first, text))
        if ranges and frame_range.first <= ranges[-1].last + 1:
            raise ValueError(f"frame ranges {text!r} are not sorted and disjoint")
        ranges.append(frame_range)
    return tuple(ranges)


def _index(digits: str, text: str) -> int:
    if not digits.isascii() or not digits.isdigit():
        raise ValueError(f"frame ranges {text!r}: {digits!r} is not a frame index")
    return int(digits)
