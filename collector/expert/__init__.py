"""The scripted expert: scoops planned from the scene, recorded as demonstrations."""

from collector.expert.demos import DemosConfig, DemosSummary, make_demos
from collector.expert.scoop import ScoopParams, run_scoop, scoop_waypoints
from collector.expert.scripted_expert import ExpertConfig, ExpertEpisode, record_expert_episode

__all__ = [
    "DemosConfig",
    "DemosSummary",
    "ExpertConfig",
    "ExpertEpisode",
    "ScoopParams",
    "make_demos",
    "record_expert_episode",
    "run_scoop",
    "scoop_waypoints",
]
