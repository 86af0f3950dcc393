"""The whole pipeline in one call: expert demos, labels, training and evaluation."""

from avil_model.pipeline.pipeline import PipelineConfig, run_pipeline

__all__ = ["PipelineConfig", "run_pipeline"]
