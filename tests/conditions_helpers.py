"""The documented example conditions file, which tests load so that it stays valid."""

from __future__ import annotations

from pathlib import Path

EXAMPLE_CONDITIONS_FILE = Path(__file__).resolve().parents[1] / "docs" / "conditions-example.toml"
