"""The two-level bootstrap: known answers on synthetic scores, and the report's pairing."""

from __future__ import annotations

import numpy as np
import pytest

from avil_model.evaluation.intervals import (
    BootstrapConfig,
    hierarchical_interval,
    run_spread,
)
from avil_model.evaluation.report import summarize


def width(samples_by_run: list[list[float]], config: BootstrapConfig | None = None) -> float:
    interval = hierarchical_interval(samples_by_run, config)
    return interval.high - interval.low


def test_equal_scores_give_a_zero_width_interval_at_their_value() -> None:
    interval = hierarchical_interval([[0.7] * 5, [0.7] * 3])
    assert interval.mean == pytest.approx(0.7)
    assert interval.low == pytest.approx(0.7) and interval.high == pytest.approx(0.7)


def test_the_trial_interval_of_a_fair_coin_matches_the_normal_approximation() -> None:
    interval = hierarchical_interval([[0.0, 1.0] * 200])
    assert interval.mean == pytest.approx(0.5)
    assert interval.low < 0.5 < interval.high
    assert width([[0.0, 1.0] * 200]) == pytest.approx(2 * 1.96 * np.sqrt(0.25 / 400), rel=0.15)


def test_intervals_shrink_with_more_trials() -> None:
    assert width([[0.0, 1.0] * 50]) < 0.5 * width([[0.0, 1.0] * 5])


def test_runs_that_disagree_widen_the_interval_beyond_the_trials_alone() -> None:
    disagreeing_runs = [[0.0] * 10, [1.0] * 10]
    pooled_as_one_run = [[0.0] * 10 + [1.0] * 10]
    assert width(disagreeing_runs) > 2 * width(pooled_as_one_run)
    assert hierarchical_interval(disagreeing_runs).mean == pytest.approx(0.5)


def test_every_run_weighs_the_same_whatever_its_trials() -> None:
    assert hierarchical_interval([[1.0], [0.0] * 9]).mean == pytest.approx(0.5)


def test_the_interval_is_reproducible_with_its_seed_and_moves_with_another() -> None:
    scores = [[0.0, 0.7, 1.0, 1.0], [0.0, 0.0, 0.7], [1.0, 0.7, 0.7, 0.0, 1.0]]
    config = BootstrapConfig(resamples=500, seed=3)
    assert hierarchical_interval(scores, config) == hierarchical_interval(scores, config)
    other = hierarchical_interval(scores, BootstrapConfig(resamples=500, seed=4))
    assert other != hierarchical_interval(scores, config)


def test_the_interval_is_the_same_whatever_order_the_trials_come_in() -> None:
    # Workers finish trials in any order; a resumed evaluation appends in another.
    scores = [[0.0, 0.7, 1.0, 1.0, 0.0], [0.0, 0.0, 0.7, 1.0], [1.0, 0.7, 0.7, 0.0, 1.0]]
    shuffled = [list(reversed(run)) for run in scores]
    config = BootstrapConfig(resamples=500, seed=3)
    assert hierarchical_interval(shuffled, config) == hierarchical_interval(scores, config)


def test_the_spread_is_over_the_run_means_and_absent_for_one_run() -> None:
    spread = run_spread([[0.0, 1.0], [1.0, 1.0], [0.7]])
    assert (spread.min, spread.max) == pytest.approx((0.5, 1.0))
    assert spread.std == pytest.approx(np.std([0.5, 1.0, 0.7], ddof=1))
    assert run_spread([[0.0, 1.0]]) is None


@pytest.mark.parametrize(
    ("samples", "config", "message"),
    [
        ([], None, "at least one run"),
        ([[1.0], []], None, "every run needs at least one sample"),
        ([[1.0]], "resamples", "resamples must be at least 1, got 0"),
    ],
)
def test_bad_input_is_a_clear_error(samples: list, config: str | None, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        hierarchical_interval(samples, BootstrapConfig(resamples=0) if config else None)


def row(run: str, method: str, trial_index: int, score: float, **scene: object) -> dict:
    """A result row as the runner writes it, tagged with its run."""
    fields = {"bowl": "TG", "food": "granular", "position": "P1", "distractors": False, **scene}
    name = "distractors" if fields["distractors"] else "clear"
    key = f"{method}/{fields['bowl']}/{fields['food']}/{fields['position']}/{name}/{trial_index}"
    seed = 100 * trial_index + len(run)
    return {"key": key, "method": method, "trial_index": trial_index, "seed": seed, **fields,
            "score": score, "run": run}  # fmt: skip


def test_identical_methods_differ_by_exactly_zero_because_trials_pair_by_scene() -> None:
    scores = {"a": [0.0, 1.0, 0.7, 1.0], "b": [1.0, 0.0, 0.0, 0.7]}
    rows = [
        row(run, method, index, score)
        for run, run_scores in scores.items()
        for method in ("avil", "baseline")
        for index, score in enumerate(run_scores)
    ]
    overall = summarize(rows, {})["overall"]
    assert overall["avil_minus_baseline"] == {"mean": 0.0, "low": 0.0, "high": 0.0}
    assert overall["means"]["avil"]["high"] - overall["means"]["avil"]["low"] > 0.3
    assert overall["runs"] == 2 and overall["trials"] == {"avil": 8, "baseline": 8}


def test_the_distractor_effect_pairs_each_trial_with_its_clear_scene() -> None:
    rows = []
    for index, score in enumerate([1.0, 0.7, 1.0, 0.7]):
        rows.append(row("a", "avil", index, score))
        rows.append(row("a", "avil", index, score - 0.7, distractors=True))
    (entry,) = summarize(rows, {})["distractors"]
    effect = entry["means"]["avil"]["with_minus_without"]
    assert effect == pytest.approx({"mean": -0.7, "low": -0.7, "high": -0.7})
    without = entry["means"]["avil"]["without"]
    assert without["high"] - without["low"] > 0.2
    assert entry["trials"] == {"avil": 8}


def test_runs_with_different_grids_are_compared_on_the_trials_they_share() -> None:
    rows = [
        row("a", "baseline", 0, 1.0),
        row("a", "baseline", 1, 0.0),
        row("b", "baseline", 0, 0.7),
    ]
    summary = summarize(rows, {})
    assert summary["trials"] == 2
    assert summary["overall"]["means"]["baseline"]["mean"] == pytest.approx(0.85)
    assert summary["grid_note"].startswith("The runs' grids differ: 1 trials not in every run")
    assert "(a 1)" in summary["grid_note"] and "\n" not in summary["grid_note"]


def test_groups_list_the_papers_conditions_in_its_order_whatever_order_the_rows_come_in() -> None:
    scenes = [("PL", "P3"), ("lab-bowl", "P2"), ("TG", "P2"), ("PS", "P1"), ("TG", "lab-spot")]
    rows = [row("a", "avil", 0, 1.0, bowl=bowl, position=position) for bowl, position in scenes]
    groups = summarize(rows, {})["groups"]
    assert [entry["name"] for entry in groups["bowl"]] == ["TG", "PS", "PL", "lab-bowl"]
    assert [entry["name"] for entry in groups["position"]] == ["P1", "P2", "P3", "lab-spot"]
