"""Every benchmark script in bench/ imports against the current code: a renamed or moved name
fails here, not when someone next runs the benchmark."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "bench"


def test_every_benchmark_script_imports() -> None:
    scripts = sorted(path.stem for path in BENCH.glob("*.py"))
    assert len(scripts) > 10
    check = "import importlib, sys\nfor name in sys.argv[1:]:\n    importlib.import_module(name)\n"
    result = subprocess.run(
        [sys.executable, "-c", check, *scripts],
        cwd=BENCH,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
