"""The simulated feeding scene: conditions, MuJoCo scene, physics, camera and scoring."""

from collector.sim.bowl_box import bowl_box_px
from collector.sim.camera import intrinsics_from_config, project_points
from collector.sim.condition_file import load_conditions
from collector.sim.conditions import (
    BOWLS,
    DISTRACTORS,
    FOODS,
    PAPER_CONDITIONS,
    POSITIONS_M,
    BowlSpec,
    ConditionSet,
    FoodSpec,
)
from collector.sim.feeding_sim import FeedingSim
from collector.sim.food_state import food_state, success_score
from collector.sim.ik import IKConfig, SpoonIK
from collector.sim.render import SceneCamera
from collector.sim.scene import Scene, build_scene
from collector.sim.scene_config import CameraConfig, SceneConfig, ScoreThresholds
from collector.sim.station import SimStation
from collector.sim.table_region import TableRegion

__all__ = [
    "BOWLS",
    "DISTRACTORS",
    "FOODS",
    "PAPER_CONDITIONS",
    "POSITIONS_M",
    "BowlSpec",
    "CameraConfig",
    "ConditionSet",
    "FeedingSim",
    "FoodSpec",
    "IKConfig",
    "Scene",
    "SceneCamera",
    "SceneConfig",
    "ScoreThresholds",
    "SimStation",
    "SpoonIK",
    "TableRegion",
    "bowl_box_px",
    "build_scene",
    "food_state",
    "intrinsics_from_config",
    "load_conditions",
    "project_points",
    "success_score",
]
