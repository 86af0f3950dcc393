"""`avil-recordings` through `main()`, and once as a separate process."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from collector.recording import cli as recordings_cli
from collector.recording import contract
from collector.recording.types import Outcome
from tests.recording_helpers import flipped, recording_layout, write_episode

REPO_ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    write_episode(tmp_path, "scored", range(45), outcome=Outcome(0.7, 1.0))
    write_episode(tmp_path, "gappy", [0, 1, 3])
    contract.partial_path(tmp_path, "crashed").write_bytes(b"")
    (tmp_path / "notes.mcap").write_text("not a recording")
    return tmp_path


def test_list_shows_conditions_frames_duration_and_outcome(folder, capsys):
    assert recordings_cli.main(["list", str(folder)]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()[1:-1]}
    assert lines["scored.mcap"].split() == [
        "scored.mcap", "PS", "liquid", "P2", "45", "1.5", "score", "1", "(override", "of", "0.7)"
    ]  # fmt: skip
    assert lines["gappy.mcap"].split()[4:] == ["3", "0.1", "unscored"]
    assert "partial" in lines["crashed.partial.mcap"] and "recover" in lines["crashed.partial.mcap"]
    assert "not an MCAP file" in lines["notes.mcap"]


def test_show_prints_the_metadata_and_topics(folder, capsys):
    assert recordings_cli.main(["show", str(folder / "scored.mcap")]) == 0
    out = capsys.readouterr().out
    assert "operator: expert:test" in out
    assert "frames: 45 (1.50 s at 30 Hz)" in out
    assert f"  {contract.TOPIC_JOINT_STATES}: 45" in out
    assert '"food": "liquid"' in out


def test_verify_exits_1_with_the_reason(folder, capsys):
    assert recordings_cli.main(["verify", str(folder / "scored.mcap")]) == 0
    assert capsys.readouterr().out.endswith("scored.mcap: ok (45 frames)\n")
    assert recordings_cli.main(["verify", str(folder / "gappy.mcap")]) == 1
    assert "broken cadence: frame 2" in capsys.readouterr().out


def test_bad_input_is_one_line_on_stderr_and_exit_2(folder, capsys):
    assert recordings_cli.main(["show", str(folder / "notes.mcap")]) == 2
    assert recordings_cli.main(["list", str(folder / "missing")]) == 2
    assert recordings_cli.main(["delete", "--yes", str(REPO_ROOT / "pyproject.toml")]) == 2
    errors = capsys.readouterr().err.splitlines()
    assert len(errors) == 3 and all(line.startswith("avil-recordings: error: ") for line in errors)
    assert "not an MCAP file" in errors[0]
    assert (REPO_ROOT / "pyproject.toml").exists()


def test_delete_asks_unless_told_yes(folder, monkeypatch, capsys):
    target = folder / "gappy.mcap"
    monkeypatch.setattr("builtins.input", lambda prompt: "n")
    assert recordings_cli.main(["delete", str(target)]) == 1
    assert target.exists()
    monkeypatch.setattr("builtins.input", lambda prompt: "y")
    assert recordings_cli.main(["delete", str(target)]) == 0
    assert not target.exists()
    assert recordings_cli.main(["delete", "--yes", str(folder / "scored.mcap")]) == 0
    assert not (folder / "scored.mcap").exists()


def test_recover_reports_each_partial(folder, capsys):
    assert recordings_cli.main(["recover", str(folder)]) == 1
    out = capsys.readouterr().out
    assert "not recovered:" in out and "crashed.partial.mcap" in out


def test_the_console_script_points_at_main():
    scripts = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["avil-recordings"] == "collector.recording.cli:main"


def test_as_a_separate_process(folder):
    def run(*arguments: str) -> subprocess.CompletedProcess[str]:
        command = [sys.executable, "-m", "collector.recording.cli", *arguments]
        env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
        return subprocess.run(command, capture_output=True, text=True, env=env, timeout=60)

    listed = run("list", str(folder))
    assert listed.returncode == 0 and "scored.mcap" in listed.stdout
    broken = run("show", str(folder / "notes.mcap"))
    assert broken.returncode == 2 and broken.stdout == ""
    assert broken.stderr.count("\n") == 1 and "Traceback" not in broken.stderr
    assert "notes.mcap: not an MCAP file" in broken.stderr


def test_show_reads_every_chunk_and_fails_on_a_damaged_one(tmp_path: Path, capsys) -> None:
    whole = write_episode(tmp_path / "written", "episode", range(30)).read_bytes()
    path = tmp_path / "episode.mcap"
    path.write_bytes(flipped(whole, [(recording_layout(whole, 30).chunks[2].end - 1, 0x10)]))

    assert recordings_cli.main(["show", str(path)]) == 1
    captured = capsys.readouterr()
    assert "frames: 30 (1.00 s at 30 Hz)" in captured.out
    assert "chunks: damaged: 1 of 5 chunks unreadable" in captured.out
    assert "CRC mismatch), frames 14-20" in captured.out
    [error] = captured.err.splitlines()
    assert error.startswith(f"{path}: damaged: 1 of 5 chunks") and "recover FILE" in error

    assert recordings_cli.main(["recover", str(path)]) == 0
    assert capsys.readouterr().out == (
        f"episode.mcap -> {path}: 23 frames, 7 lost (14-20); "
        "the damaged file is kept as episode.mcap.broken\n"
    )
    assert recordings_cli.main(["show", str(path)]) == 0
    out = capsys.readouterr().out
    assert "chunks: every chunk's CRC matches (" in out
    assert "recovery: recovered, 7 frames lost (14-20), from episode.mcap at " in out
    assert recordings_cli.main(["verify", str(path)]) == 0
    assert recordings_cli.main(["recover", str(path)]) == 2
    assert "nothing to recover" in capsys.readouterr().err
