"""Evaluation: closed-loop rollouts of AVIL and the baseline over the grid, and the report."""

from avil_model.evaluation.avil_rollout_policy import AvilRolloutPolicy
from avil_model.evaluation.baseline import (
    BaselineConfig,
    BaselinePolicy,
    BowlDetector,
    SimBowlDetector,
)
from avil_model.evaluation.grid import GridSpec, Trial, build_grid
from avil_model.evaluation.intervals import BootstrapConfig, Interval, hierarchical_interval
from avil_model.evaluation.report import write_report
from avil_model.evaluation.rollout import (
    Observation,
    Policy,
    RolloutConfig,
    run_rollout,
)
from avil_model.evaluation.runner import EvaluationConfig, run_evaluation
from collector.station.trial import TrialResult

__all__ = [
    "AvilRolloutPolicy",
    "BaselineConfig",
    "BaselinePolicy",
    "BootstrapConfig",
    "BowlDetector",
    "EvaluationConfig",
    "GridSpec",
    "Interval",
    "Observation",
    "Policy",
    "RolloutConfig",
    "SimBowlDetector",
    "Trial",
    "TrialResult",
    "build_grid",
    "hierarchical_interval",
    "run_evaluation",
    "run_rollout",
    "write_report",
]
