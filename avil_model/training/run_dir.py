"""The run folder: its config, and whether a run there may start or resume."""

from __future__ import annotations

import json
import os
from pathlib import Path

from avil_model.checkpoint import latest_checkpoint
from avil_model.config import TrainConfig
from avil_model.errors import TrainingInputError

CONFIG_JSON = "config.json"
# The rest must match the run's config; a lower learning rate continues a diverged run.
MAY_CHANGE_ON_RESUME = ("resume", "device", "threads", "stage1_lr", "stage2_lr")


def prepare_run_dir(config: TrainConfig, write: bool) -> Path | None:
    """Check `config.output` against `config.resume`; write config.json when `write`.
    Returns the checkpoint to resume from, or None to start from scratch."""
    run_dir = config.output
    checkpoint = latest_checkpoint(run_dir) if run_dir.is_dir() else None
    config_path = run_dir / CONFIG_JSON
    if not config.resume:
        if checkpoint is not None:
            raise TrainingInputError(
                f"{run_dir}: already holds a run; pass --resume to continue it "
                "or --output for a new folder"
            )
    elif config_path.is_file():
        _check_same_run(config, config_path)
    if write:
        run_dir.mkdir(parents=True, exist_ok=True)
        temp = config_path.with_suffix(".json.tmp")
        temp.write_text(json.dumps(config.to_dict(), indent=2))
        os.replace(temp, config_path)
    return checkpoint


def _check_same_run(config: TrainConfig, config_path: Path) -> None:
    try:
        saved = json.loads(config_path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise TrainingInputError(f"{config_path}: unreadable run config: {error}") from error
    current = json.loads(json.dumps(config.to_dict()))
    # A run started before an option existed ran with its default.
    defaults = json.loads(json.dumps(TrainConfig(recordings=config.recordings).to_dict()))
    changed = sorted(
        key
        for key in set(saved) | set(current)
        if key not in MAY_CHANGE_ON_RESUME and saved.get(key, defaults.get(key)) != current.get(key)
    )
    if changed:
        raise TrainingInputError(
            f"{config_path}: --resume with different {', '.join(changed)} than the run was "
            "started with; give the same options, or --output for a new run"
        )
