"""The feeding-station seam: what a simulated or a real station offers its drivers."""

from collector.station.description import StationDescription
from collector.station.protocol import CameraFrame, GroundTruth, Station

__all__ = ["CameraFrame", "GroundTruth", "Station", "StationDescription"]
