"""The whole pipeline, tiny: expert demos → verified masks → training → a scored AVIL rollout."""

from __future__ import annotations

import json
from pathlib import Path

from avil_model.config import NetworkConfig, TrainConfig
from avil_model.evaluation.grid import GridSpec
from avil_model.evaluation.rollout import RolloutConfig
from avil_model.pipeline import cli
from avil_model.pipeline.pipeline import PipelineConfig, run_pipeline
from avil_model.training.trained_conditions import trained_conditions


def test_tiny_pipeline_trains_and_scores_avil_against_the_baseline(tmp_path: Path) -> None:
    config = PipelineConfig(
        output=tmp_path / "pipeline",
        episodes=3,
        labeled_frames=90,
        train=TrainConfig(
            recordings=Path(),
            network=NetworkConfig(image_width_px=48, image_height_px=36),
            stage1_epochs=2,
            stage2_epochs=2,
            validation_fraction=0.34,
        ),
        grid=GridSpec(
            bowls=("TG", "PS"),
            foods=("granular",),
            positions=("P1",),
            trials=1,
            distractor_test=False,
        ),
        rollout=RolloutConfig(timeout_s=4.0),
        workers=1,
    )
    record = run_pipeline(config)

    assert 80 <= record["verified_frames"] <= 100
    results = [
        json.loads(line)
        for line in (config.output / "eval" / "results.jsonl").read_text().splitlines()
    ]
    assert sorted((row["method"], row["bowl"]) for row in results) == [
        ("avil", "PS"),
        ("avil", "TG"),
        ("baseline", "PS"),
        ("baseline", "TG"),
    ]
    assert all(row["score"] in (0.0, 0.7, 1.0) for row in results)
    assert all(row["duration_s"] > 0 for row in results)
    checkpoint = config.output / "run" / "checkpoint"
    trained = trained_conditions(checkpoint)
    assert trained["bowl"] == ["TG"]
    assert trained["food"] == ["granular"]
    assert set(trained["position"]) <= {"P1", "P2", "P3"}
    assert len(trained["position"]) >= 1
    report = json.loads((config.output / "eval" / "report.json").read_text())
    zero_shot = {entry["name"]: entry["zero_shot"] for entry in report["groups"]["bowl"]}
    assert zero_shot == {"TG": False, "PS": True}
    markdown = (config.output / "pipeline.md").read_text()
    assert "| expert demos |" in markdown and "PS (zero-shot)" in markdown


def test_the_cli_evaluates_a_part_of_the_grid_and_refuses_an_unknown_name(
    tmp_path: Path, capsys
) -> None:
    config = cli.parse_config(
        ["--output", str(tmp_path), "--bowl", "TG", "--food", "liquid", "--no-distractor-test"]
    )
    assert config.grid.bowls == ("TG",) and config.grid.foods == ("liquid",)
    assert config.grid.positions == () and config.grid.distractor_test is False
    assert config.train.stage1_epochs == config.train.stage2_epochs == 200

    assert cli.main(["--output", str(tmp_path / "run"), "--bowl", "XX"]) == cli.EXIT_BAD_INPUT
    error = capsys.readouterr().err.strip()
    assert error.startswith("avil-pipeline: ") and "XX" in error and "\n" not in error
    assert not (tmp_path / "run").exists()
