"""The layer rules: import-linter's contracts in pyproject.toml, and a simulator-free reader."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_linter_contracts_are_kept() -> None:
    lint_imports = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    assert lint_imports is not None, "import-linter is not installed (./dev test installs it)"
    result = subprocess.run(
        [lint_imports, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


def test_recording_and_labeler_load_without_a_simulator_or_torch() -> None:
    """Every module of collector.recording and labeler imports in a fresh interpreter without
    pulling in mujoco or torch: a labeler or a reader runs on a machine without either."""
    script = """
import importlib, pkgutil, sys
import collector.recording, labeler
for package in (collector.recording, labeler):
    for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        importlib.import_module(info.name)
print(sorted(name for name in ("mujoco", "torch", "mink", "viser") if name in sys.modules))
"""
    result = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_every_module_imports_first() -> None:
    """Each module of the project imports as the first one of the project loaded, so no
    import cycle depends on which module a user (or a worker process) happens to load first.
    Third-party packages stay loaded between modules; only the project's are dropped."""
    script = """
import importlib, pkgutil, sys
roots = ("collector", "labeler", "avil_model", "web")
names = []
for root in roots:
    package = importlib.import_module(root)
    names.append(root)
    names += [info.name for info in pkgutil.walk_packages(package.__path__, root + ".")]
failures = []
for name in names:
    for loaded in [m for m in sys.modules if m.split(".")[0] in roots]:
        del sys.modules[loaded]
    try:
        importlib.import_module(name)
    except Exception as error:
        failures.append(f"{name}: {type(error).__name__}: {error}")
print(len(names))
print("\\n".join(failures))
"""
    result = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr
    count, *failures = result.stdout.strip().split("\n")
    assert int(count) > 100
    assert not [line for line in failures if line], "\n".join(failures)
