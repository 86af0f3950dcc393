"""The whole pipeline, tiny, for two seeds: expert demos → verified masks → training → scored
AVIL rollouts per seed, then one report over both."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from avil_model.config import NetworkConfig, RetargetRecipe, TrainConfig
from avil_model.evaluation.grid import GridSpec
from avil_model.evaluation.rollout import RolloutConfig
from avil_model.pipeline import cli
from avil_model.pipeline.pipeline import PipelineConfig, run_pipeline
from avil_model.training.trained_conditions import trained_conditions


def test_tiny_pipeline_trains_and_scores_avil_against_the_baseline_per_seed(
    tmp_path: Path,
) -> None:
    config = PipelineConfig(
        output=tmp_path / "pipeline",
        episodes=2,
        labeled_frames=90,
        train=TrainConfig(
            recordings=Path(),
            network=NetworkConfig(image_width_px=48, image_height_px=36),
            stage1_epochs=2,
            stage2_epochs=2,
            validation_fraction=0.5,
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
        seeds=(0, 1),
    )
    record = run_pipeline(config)

    assert [seed_record["seed"] for seed_record in record["seeds"]] == [0, 1]
    for seed_record in record["seeds"]:  # the stride rounds up, each episode's range too
        assert 45 <= seed_record["verified_frames"] <= 90 + 2
    seed_0 = config.output / "seed-0"
    results = [
        json.loads(line) for line in (seed_0 / "eval" / "results.jsonl").read_text().splitlines()
    ]
    assert sorted((row["method"], row["bowl"]) for row in results) == [
        ("avil", "PS"),
        ("avil", "TG"),
        ("baseline", "PS"),
        ("baseline", "TG"),
    ]
    assert all(row["score"] in (0.0, 0.7, 1.0) for row in results)
    assert all(row["duration_s"] > 0 for row in results)
    checkpoint = seed_0 / "run" / "checkpoint"
    trained = trained_conditions(checkpoint)
    assert trained["bowl"] == ["TG"]
    assert trained["food"] == ["granular"]
    assert set(trained["position"]) <= {"P1", "P2", "P3"}
    assert len(trained["position"]) >= 1
    seed_report = json.loads((seed_0 / "eval" / "report.json").read_text())
    assert seed_report["runs"] == ["seed-0"]
    report = json.loads((config.output / "report.json").read_text())
    assert report["runs"] == ["seed-0", "seed-1"]
    assert report["overall"]["trials"] == {"avil": 4, "baseline": 4}
    difference = report["overall"]["avil_minus_baseline"]
    assert difference["low"] <= difference["mean"] <= difference["high"]
    zero_shot = {entry["name"]: entry["zero_shot"] for entry in report["groups"]["bowl"]}
    assert zero_shot == {"TG": False, "PS": True}
    assert all((config.output / chart).is_file() for chart in report["charts"])
    markdown = (config.output / "pipeline.md").read_text()
    assert "| seed 0 | seed 1 |" in markdown and "| demos |" in markdown
    assert "PS (zero-shot)" in markdown and "resample the 2 runs" in markdown
    assert (seed_0 / "pipeline.md").read_text().startswith("# avil pipeline")

    # The same pipeline on demos given as a folder (as from the teleop page): no new demos.
    own = replace(
        config,
        output=tmp_path / "own",
        recordings=seed_0 / "recordings",
        seeds=(3,),
        grid=replace(config.grid, bowls=("TG",)),
    )
    (own_record,) = run_pipeline(own)["seeds"]
    assert own_record["episodes"] == 2
    assert not (own.output / "seed-3" / "recordings").exists()
    assert trained_conditions(own.output / "seed-3" / "run" / "checkpoint")["bowl"] == ["TG"]


def test_the_cli_evaluates_a_part_of_the_grid_and_refuses_an_unknown_name(
    tmp_path: Path, capsys
) -> None:
    config = cli.parse_config(
        ["--output", str(tmp_path), "--bowl", "TG", "--food", "liquid", "--no-distractor-test"]
    )
    assert config.grid.bowls == ("TG",) and config.grid.foods == ("liquid",)
    assert config.grid.positions == () and config.grid.distractor_test is False
    assert config.train.stage1_epochs == config.train.stage2_epochs == 200
    assert config.seeds == (0,)
    assert cli.parse_config(["--seeds", "0", "1", "2"]).seeds == (0, 1, 2)
    lattice = cli.parse_config(
        ["--region", "--region-layout", "lattice", "--lattice-spacing-m", "0.1"]
    )
    assert lattice.region is not None and lattice.region_layout == "lattice"
    assert lattice.lattice_spacing_m == 0.1
    near = cli.parse_config(["--region", "--region-radius-m", "0.34", "0.62"])
    assert near.region is not None and near.region.radius_range_m == (0.34, 0.62)
    assert near.region.bearing_range_deg == lattice.region.bearing_range_deg == (10.0, 140.0)
    retargeted = cli.parse_config(["--retargets", "8"]).train
    assert retargeted.stage2_retargets == 8 and retargeted.stage1_epochs == 200
    assert retargeted.stage2_epochs == 22  # 200 / 9 epochs of 9 times the samples
    recipe = RetargetRecipe()
    assert retargeted.stage2_retarget_nearest_m == recipe.nearest_margin_m
    assert retargeted.stage2_hold_kept_s == recipe.hold_kept_s
    plain = cli.parse_config([]).train
    assert plain.stage2_retargets == 0 and plain.stage2_retarget_nearest_m is None
    assert plain.stage2_hold_kept_s is None and plain.stage2_epochs == 200
    with pytest.raises(ValueError, match="placements_per_demo must be >= 1, got 0"):
        RetargetRecipe(0)

    for argv, message in (
        (["--bowl", "XX"], "XX"),
        (["--seeds"], "no seed to run"),
        (["--seeds", "1", "2", "1"], "seed 1 given twice"),
        (["--region-layout", "lattice"], "needs a region (--region)"),
        (["--region", "--region-radius-m", "0.2", "0.6"], "leaves the reachable table"),
        (["--region-radius-m", "0.34", "0.62"], "--region-radius-m and --region-bearing-deg need"),
        (["--recordings", str(tmp_path)], "no recordings to train on"),
        (["--recordings", str(tmp_path), "--region"], "with --recordings there are none"),
        (["--retargets", "-1"], "--retargets must be >= 0"),
    ):
        assert cli.main(["--output", str(tmp_path / "run"), *argv]) == cli.EXIT_BAD_INPUT
        error = capsys.readouterr().err.strip()
        assert error.startswith("avil-pipeline: ") and message in error and "\n" not in error
        assert not (tmp_path / "run").exists()
