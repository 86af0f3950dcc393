"""The catalog of a folder (`list_recordings`, which `avil-recordings list`, the labeler and the
teleop page list from): one bad entry is listed with its problem and every other one as usual;
damaged and recovered recordings say so."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from collector.recording import cli as recordings_cli
from collector.recording.catalog import list_recordings
from collector.recording.recovery import recover_damaged
from tests.recording_helpers import flipped, recording_layout, write_episode

NOT_UTF8_NAME = os.fsdecode(b"caf\xe9.mcap")  # a Latin-1 name


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """Good, damaged and recovered recordings beside every kind of bad entry."""
    folder = tmp_path / "recordings"
    write_episode(folder, "good", range(10))
    outside = write_episode(tmp_path / "elsewhere", "secret", range(3))
    (folder / "outside.mcap").symlink_to(outside)
    (folder / "inside.mcap").symlink_to(folder / "good.mcap")
    (folder / "dangling.mcap").symlink_to(folder / "nowhere.mcap")
    (folder / "loop.mcap").symlink_to(folder / "loop.mcap")
    (folder / "long.mcap").symlink_to(folder / ("n" * 300 + ".mcap"))
    (folder / "x.mcap").mkdir()
    os.mkfifo(folder / "fifo.mcap")
    (folder / NOT_UTF8_NAME).write_bytes((folder / "good.mcap").read_bytes())
    whole = write_episode(tmp_path / "elsewhere", "damaged", range(30)).read_bytes()
    damaged = flipped(whole, [(recording_layout(whole, 30).chunks[1].end - 1, 1)])
    (folder / "damaged.mcap").write_bytes(damaged)
    (folder / "recovered.mcap").write_bytes(damaged)
    recover_damaged(folder / "recovered.mcap")
    return folder


def test_one_bad_entry_is_listed_with_its_problem_and_the_rest_as_usual(folder: Path) -> None:
    listings = {listing.path.name: listing for listing in list_recordings(folder)}

    assert sorted(listings) == sorted(
        [
            "good.mcap", "inside.mcap", "outside.mcap", "dangling.mcap", "loop.mcap",
            "long.mcap", "x.mcap", "fifo.mcap", NOT_UTF8_NAME, "damaged.mcap", "recovered.mcap",
        ]
    )  # fmt: skip
    problems = {name: listing.problem for name, listing in listings.items()}
    assert problems["good.mcap"] is None and listings["good.mcap"].frame_count == 10
    assert problems["inside.mcap"] is None and listings["inside.mcap"].frame_count == 10
    assert problems["outside.mcap"] == "a link to a file outside the folder"
    assert problems["dangling.mcap"] == "a link to nothing"
    assert problems["loop.mcap"] == "cannot be read: Too many levels of symbolic links"
    assert problems["long.mcap"] == "cannot be read: File name too long"
    assert problems["x.mcap"] == "a folder, not a recording file"
    assert problems["fifo.mcap"] == "not a regular file"
    assert problems[NOT_UTF8_NAME] == "the file name is not UTF-8"
    for name, listing in listings.items():
        if listing.problem is not None and name != "damaged.mcap":
            assert listing.frame_count == 0 and listing.bowl is None


def test_a_damaged_recording_is_not_listed_as_good(folder: Path) -> None:
    [damaged] = [
        listing for listing in list_recordings(folder) if listing.path.name == "damaged.mcap"
    ]
    assert damaged.problem.startswith("damaged: 1 of 5 chunks unreadable (at byte ")
    assert damaged.problem.endswith(
        ": CRC mismatch), frames 7-13 (run `avil-recordings recover damaged.mcap`)"
    )
    assert damaged.frame_count == 30 and damaged.bowl == "PS"  # what the summary says


def test_a_recovered_recording_is_listed_with_what_it_lost(folder: Path) -> None:
    [recovered] = [
        listing for listing in list_recordings(folder) if listing.path.name == "recovered.mcap"
    ]
    assert recovered.problem is None and recovered.frame_count == 23
    assert recovered.recovery_note == "recovered, 7 frames lost (7-13)"


def test_avil_recordings_list_prints_every_entry(
    folder: Path, capsys: pytest.CaptureFixture
) -> None:
    assert recordings_cli.main(["list", str(folder)]) == 0
    out = capsys.readouterr().out
    lines = {line.split()[0]: line for line in out.splitlines()[1:-1]}
    assert len(lines) == 11 and out.splitlines()[-1] == f"11 file(s) in {folder}"
    assert lines["good.mcap"].split()[1:] == ["PS", "liquid", "P2", "10", "0.3", "unscored"]
    assert lines["recovered.mcap"].split()[4:] == [
        "23", "0.8", "recovered,", "7", "frames", "lost", "(7-13);", "unscored"
    ]  # fmt: skip
    assert "a link to a file outside the folder" in lines["outside.mcap"]
    assert "caf\\xe9.mcap" in lines  # the byte that is not UTF-8 shown escaped
    assert "damaged: 1 of 5 chunks unreadable" in lines["damaged.mcap"]


def test_a_folder_that_cannot_be_listed_is_one_error(tmp_path: Path, capsys) -> None:
    too_long = tmp_path / ("n" * 300)
    assert recordings_cli.main(["list", str(too_long)]) == 2
    [error] = capsys.readouterr().err.splitlines()
    assert error.startswith("avil-recordings: error: ") and "File name too long" in error
