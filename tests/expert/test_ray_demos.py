"""`avil-demos --ray`: episodes recorded by Ray workers come back to this machine's folder as
finished recordings, the same episodes the local run makes."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest

from collector.executor import ExecutorConfig
from collector.expert.cli import main
from collector.expert.demos import SUMMARY_FILE, DemosConfig, make_demos
from collector.expert.scripted_expert import ExpertConfig
from collector.recording.verify import verify_recording
from tests.ray_helpers import free_port, ray_head

SHORT = ExpertConfig(still_s=0.2, hold_s=0.5)


@pytest.fixture(scope="module")
def ray_address() -> Iterator[str]:
    pytest.importorskip("ray")
    with ray_head(num_cpus=2) as address:
        yield address


def episode_outcomes(folder: Path) -> list[tuple]:
    summary = json.loads((folder / SUMMARY_FILE).read_text())
    return [
        (episode["file"], episode["score"], episode["food_state"], episode["frames"])
        for episode in summary["episodes"]
    ]


def test_ray_workers_return_the_episodes_the_local_run_makes(
    tmp_path: Path, ray_address: str
) -> None:
    def config(folder: Path) -> DemosConfig:
        return DemosConfig(folder=folder, episodes=2, positions=("P1", "P2"), seed=7, expert=SHORT)

    make_demos(config(tmp_path / "local"), progress=False)
    summary = make_demos(
        config(tmp_path / "ray"), progress=False, executor=ExecutorConfig(ray_address=ray_address)
    )

    assert episode_outcomes(tmp_path / "ray") == episode_outcomes(tmp_path / "local")
    assert [episode.path.parent for _, episode in summary.episodes] == [tmp_path / "ray"] * 2
    recordings = sorted(path.name for path in (tmp_path / "ray").iterdir())
    assert recordings == sorted(
        [SUMMARY_FILE, *(name for name, *_ in episode_outcomes(tmp_path / "ray"))]
    )
    for _, episode in summary.episodes:
        assert verify_recording(episode.path).problems == ()


def test_cli_names_a_head_that_does_not_answer_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("ray")
    port = free_port()

    code = main([str(tmp_path), "--episodes", "1", "--quiet", "--ray", f"127.0.0.1:{port}"])

    error = capsys.readouterr().err
    assert code == 2
    assert "no Ray head answers at" in error and f":{port} " in error
    assert error.count("\n") == 1
    assert not list(tmp_path.glob("*.mcap"))
