"""The labeler's front end: plain HTML, CSS and JavaScript files served as they are."""

from __future__ import annotations

from pathlib import Path

WEB_FOLDER = Path(__file__).resolve().parent
"""The folder holding the page's files, wherever the package is installed."""
