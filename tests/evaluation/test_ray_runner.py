"""`avil-eval --ray`: the same trials on a real local Ray head give the same rows as the local
pool, an interrupted Ray run resumes with every trial exactly once, and a missing Ray or a
head that does not answer is a one-line error."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

import avil_model.evaluation.runner as runner
from avil_model.evaluation.cli import main
from avil_model.evaluation.runner import RESULTS_FILE, EvaluationConfig, run_evaluation
from tests.evaluation_helpers import TINY_BASELINE_GRID
from tests.ray_helpers import free_port, ray_head

GRID_ARGUMENTS = [
    *("--trials", "2", "--bowl", "TG", "--food", "granular", "--position", "P1"),
    "--no-distractor-test",
]


@pytest.fixture(scope="module")
def ray_address() -> Iterator[str]:
    pytest.importorskip("ray")
    with ray_head(num_cpus=2) as address:
        yield address


@pytest.fixture(scope="module")
def local_rows(tmp_path_factory: pytest.TempPathFactory) -> list[dict]:
    """The grid on the local pool; the simulation is deterministic per seed, so any backend
    must give these rows."""
    output = tmp_path_factory.mktemp("local")
    return run_evaluation(
        EvaluationConfig(output=output, grid=TINY_BASELINE_GRID, workers=2, rollout_strips=1)
    )


def result_lines(output: Path) -> list[dict]:
    return [json.loads(line) for line in (output / RESULTS_FILE).read_text().splitlines()]


def test_ray_rows_and_strips_equal_the_local_pools(
    tmp_path: Path, ray_address: str, local_rows: list[dict], capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(
        [*GRID_ARGUMENTS, "--output", str(tmp_path), "--save-rollouts", "1", "--ray", ray_address]
    )

    assert code == 0, capsys.readouterr().err
    by_key = {row["key"]: row for row in result_lines(tmp_path)}
    assert by_key == {row["key"]: row for row in local_rows}
    # The strip is drawn on a Ray worker and comes back as bytes.
    strips = sorted((tmp_path / "rollouts").glob("*.png"))
    assert [path.name for path in strips] == ["baseline_TG_granular_P1_clear_0.png"]
    assert strips[0].stat().st_size > 10_000


def test_interrupted_ray_run_resumes_with_every_trial_once(
    tmp_path: Path, ray_address: str, local_rows: list[dict], monkeypatch: pytest.MonkeyPatch
) -> None:
    config = EvaluationConfig(output=tmp_path, grid=TINY_BASELINE_GRID, ray_address=ray_address)

    class StopAfterFirstRow(runner.tqdm):  # Ctrl-C right after the first row is stored
        def update(self, n: int = 1) -> None:
            super().update(n)
            raise KeyboardInterrupt

    monkeypatch.setattr(runner, "tqdm", StopAfterFirstRow)
    with pytest.raises(KeyboardInterrupt):
        run_evaluation(config)
    assert len(result_lines(tmp_path)) == 1
    monkeypatch.undo()

    resumed = run_evaluation(config)

    lines = result_lines(tmp_path)
    assert sorted(row["key"] for row in lines) == sorted(row["key"] for row in local_rows)
    assert resumed == local_rows


@pytest.mark.parametrize("through_auto", [False, True])
def test_a_head_that_does_not_answer_is_a_one_line_error_within_seconds(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    through_auto: bool,
) -> None:
    pytest.importorskip("ray")
    dead_port = free_port()
    dead_address = f"127.0.0.1:{dead_port}"
    if through_auto:
        monkeypatch.setenv("RAY_ADDRESS", dead_address)
    started_s = time.monotonic()

    code = main(
        [
            *GRID_ARGUMENTS,
            "--output",
            str(tmp_path),
            "--ray",
            "auto" if through_auto else dead_address,
        ]
    )

    error = capsys.readouterr().err
    assert code == 2
    assert time.monotonic() - started_s < 10
    # Ray names this machine by its own address; the port is the one given.
    assert "no Ray head answers at" in error and f":{dead_port} " in error
    assert "ray start --head" in error
    assert error.count("\n") == 1
    assert not (tmp_path / RESULTS_FILE).exists()


def test_without_ray_installed_the_error_says_how_to_install_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError

    code = main([*GRID_ARGUMENTS, "--output", str(tmp_path), "--ray", "auto"])

    error = capsys.readouterr().err
    assert code == 2
    assert "pip install 'avil[ray]'" in error and error.count("\n") == 1
