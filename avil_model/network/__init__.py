"""The AVIL network (spatial attention f1, action head f2-f4) and its trained predictor."""

from avil_model.network.avil_network import (
    ActionHead,
    AvilNetwork,
    SpatialAttention,
    attention_centroid,
)
from avil_model.network.centroid_tracker import TRACK_RADIUS, CentroidTracker
from avil_model.network.predictor import AttentionOutput, AvilPredictor, load_predictor

__all__ = [
    "TRACK_RADIUS",
    "ActionHead",
    "AttentionOutput",
    "AvilNetwork",
    "AvilPredictor",
    "CentroidTracker",
    "SpatialAttention",
    "attention_centroid",
    "load_predictor",
]
