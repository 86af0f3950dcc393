"""Frame ranges as recovery writes them into a recording: `140-146,200`, and back."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collector.recording.frame_ranges import (
    FrameRange,
    format_ranges,
    missing_ranges,
    parse_ranges,
    ranges_of,
)

FRAME_SETS = st.sets(st.integers(0, 300), max_size=60)


@settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(frames=FRAME_SETS, frame_count=st.integers(0, 320))
def test_ranges_name_exactly_the_frames_and_read_back(frames: set[int], frame_count: int) -> None:
    ranges = ranges_of(frames)
    assert {n for r in ranges for n in range(r.first, r.last + 1)} == frames
    assert all(a.last + 1 < b.first for a, b in itertools.pairwise(ranges))
    assert parse_ranges(format_ranges(ranges)) == ranges
    missing = missing_ranges(frames, frame_count)
    assert {n for r in missing for n in range(r.first, r.last + 1)} == set(
        range(frame_count)
    ) - frames


def test_the_text_form() -> None:
    assert format_ranges(ranges_of([140, 141, 142, 200, 7])) == "7,140-142,200"
    assert parse_ranges("") == ()
    assert missing_ranges([0, 1, 5], 10**12) == (FrameRange(2, 4), FrameRange(6, 10**12 - 1))


@pytest.mark.parametrize(
    "text", ["3-1", "1,1", "2-4,4-6", "1-2,3", "-1", "a", "1-", "١", " 1", "1,"]
)
def test_text_that_is_not_sorted_disjoint_ranges_is_refused(text: str) -> None:
    with pytest.raises(ValueError, match="frame range"):
        parse_ranges(text)
