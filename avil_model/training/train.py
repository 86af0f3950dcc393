"""`train`: both stages of the AVIL network on a recordings folder, into a run folder.

    from avil_model.training.train import train
    result = train(TrainConfig(recordings=Path("recordings"), output=Path("runs/tg")))

The run folder gets config.json, the checkpoint (see `avil_model.checkpoint`), metrics.csv,
loss_curves.png, attention_overlays.png and attention_quality.json. With `resume`, a killed
run continues from its last checkpoint and, on CPU, reproduces the losses of an
uninterrupted run. With `stage1_from`, f1 comes from another run's checkpoint (trained on
the same episodes) and only stage 2 trains: a sweep over the head on one f1.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.nn.parallel import DistributedDataParallel
from tqdm import tqdm

from avil_model.checkpoint import (
    CHECKPOINTS_DIR,
    read_model,
    read_train_state,
    write_checkpoint,
)
from avil_model.config import TrainConfig
from avil_model.data.episodes import Episode, LabelSource, labeler_source, load_episodes
from avil_model.data.final_hold import sample_end_frames
from avil_model.data.retarget import RetargetConfig, retarget_episodes
from avil_model.data.samples import (
    JointNormalization,
    RetargetedEpisode,
    SplitSamples,
    build_split,
    split_episodes,
)
from avil_model.data.training_camera import TRAINING_CAMERA_KEY, TrainingCamera
from avil_model.errors import TrainingDiverged, TrainingInputError
from avil_model.network.avil_network import AvilNetwork
from avil_model.training import run_files
from avil_model.training.distributed import Processes, start_processes, stop_processes
from avil_model.training.loop import EpochTally, NonFiniteLoss, Stage, run_stage
from avil_model.training.quality import AttentionQuality
from avil_model.training.run_dir import prepare_run_dir
from avil_model.training.stages import action_stage, attention_stage, validation_attention
from avil_model.training.train_state import (
    Position,
    load_optimizer,
    optimizer_tensors,
    restore_rng,
    rng_tensors,
)
from avil_model.training.trained_conditions import TRAINED_CONDITIONS_KEY, conditions_of
from collector.recording import contract
from collector.sim.ik import SpoonIK
from collector.sim.table_region import TableRegion

QUALITY_JSON = "attention_quality.json"
ATTENTION_PREFIX = "attention."  # f1's keys in AvilNetwork's state dict
F1_SHAPE_KEYS = ("image_width_px", "image_height_px", "conv_widths", "attention_kernel_px")
OVERLAY_FRAMES = 8


@dataclass(frozen=True)
class RunResult:
    run_dir: Path
    checkpoint: Path | None  # the final checkpoint folder
    rows: list[dict[str, Any]]  # metrics.csv as dicts
    quality: AttentionQuality  # f1 on the validation episodes' labeled frames


def train(config: TrainConfig, label_source: LabelSource | None = None) -> RunResult:
    """Train stage 1 then stage 2 (or continue them with `config.resume`)."""
    processes = start_processes(config.device, config.threads)
    try:
        return _Run(config, label_source or labeler_source(config.verified_only), processes).run()
    finally:
        stop_processes(processes)


class _Run:
    def __init__(self, config: TrainConfig, label_source: LabelSource, processes: Processes):
        self.config, self.processes, self.device = config, processes, processes.device
        retarget_region = _retarget_region(config)
        loaded = load_episodes(config.recordings, config.network, config.conditions, label_source)
        episodes, self.camera = loaded.episodes, loaded.camera
        train_episodes, validation_episodes = split_episodes(
            episodes, config.validation_fraction, config.seed
        )
        _require_labels(config.recordings, episodes, train_episodes)
        self.resume_from = prepare_run_dir(config, write=processes.is_main)
        retargeted = _retargeted(
            train_episodes, self.camera, config, retarget_region, processes.is_main
        )
        self.normalization = JointNormalization.fit(
            [episode.joints_rad for episode in train_episodes]
            + [virtual.joints_rad for virtual in retargeted]
        )
        train_trajectories = [episode.joints_rad for episode in train_episodes] + [
            virtual.joints_rad for virtual in retargeted
        ]
        self.train = build_split(
            train_episodes,
            config.network,
            self.normalization,
            retargeted,
            _sample_ends(config, train_trajectories, self.camera),
        )
        self._trained_conditions = conditions_of(
            [episode.scene_config for episode in train_episodes]
        )
        self.validation = build_split(
            validation_episodes,
            config.network,
            self.normalization,
            sample_ends=_sample_ends(
                config, [episode.joints_rad for episode in validation_episodes], self.camera
            ),
        )
        torch.manual_seed(config.seed)
        self.model = AvilNetwork(
            config.network, torch.from_numpy(self.normalization.step_scale)
        ).to(self.device, memory_format=torch.channels_last)
        self.rows: list[dict[str, Any]] = []
        self.checkpoint: Path | None = self.resume_from

    def run(self) -> RunResult:
        position, tally, state_tensors, state = Position(1, 0, 0), EpochTally(), {}, {}
        if self.resume_from is not None:
            position, tally, state_tensors, state = self._load(self.resume_from)
        elif self.config.stage1_from is not None:
            self._take_attention(self.config.stage1_from)
            position = Position(2, 0, 0)
        if position.stage == 1:
            attention = self.model.attention
            optimizer = torch.optim.Adam(attention.parameters(), lr=self.config.stage1_lr)
            stage = attention_stage(
                self._parallel(attention),
                attention,
                self.train,
                self.validation,
                self.config,
                self.device,
            )
            self._run_stage(stage, optimizer, position, tally, state_tensors, state)
            position, tally = Position(2, 0, 0), EpochTally()
        head = self.model.head
        optimizer = torch.optim.Adam(head.parameters(), lr=self.config.stage2_lr)
        stage = action_stage(
            self._parallel(head),
            head,
            self.model.attention,
            self.train,
            self.validation,
            self.normalization,
            self.config,
            self.device,
        )
        self._run_stage(stage, optimizer, position, tally, state_tensors, state)
        return self._finish()

    def _run_stage(
        self,
        stage: Stage,
        optimizer: torch.optim.Optimizer,
        position: Position,
        tally: EpochTally,
        state_tensors: dict[str, torch.Tensor],
        state: dict[str, Any],
    ) -> None:
        if state.get("position", {}).get("stage") == stage.number and "optimizer" in state:
            load_optimizer(optimizer, state_tensors, state["optimizer"])

        def save(at: Position, at_tally: EpochTally) -> None:
            self._save(at, at_tally, optimizer)

        try:
            run_stage(
                stage,
                optimizer,
                position,
                tally,
                self.rows,
                self.processes,
                seed=self.config.seed,
                batch_size=self.config.batch_size,
                checkpoint_every_steps=self.config.checkpoint_every_steps,
                save=save,
            )
        except NonFiniteLoss as error:
            kept = (
                f"the last good checkpoint is {self.checkpoint}"
                if self.checkpoint is not None
                else "no checkpoint was written yet"
            )
            raise TrainingDiverged(
                f"{error}: loss is {error.loss}; training stopped and {kept}; "
                f"lower --stage{stage.number}-lr (or check the recordings) and rerun with --resume"
            ) from error
        if self.processes.is_main:
            run_files.plot_loss_curves(self.config.output, self.rows)

    def _parallel(self, module: torch.nn.Module) -> torch.nn.Module:
        if not self.processes.distributed:
            return module
        device_ids = [self.device.index] if self.device.type == "cuda" else None
        return DistributedDataParallel(module, device_ids=device_ids)

    def _save(
        self, position: Position, tally: EpochTally, optimizer: torch.optim.Optimizer
    ) -> None:
        name = f"s{position.stage}-e{position.epoch:04d}-b{position.step:06d}"
        if not self.processes.is_main:
            self.checkpoint = self.config.output / CHECKPOINTS_DIR / name
            return
        tensors, param_groups = optimizer_tensors(optimizer)
        state = {
            "position": position.to_dict(),
            "tally": tally.to_dict(),
            "rows": self.rows,
            "world_size": self.processes.world_size,
            "optimizer": param_groups,
        }
        self.checkpoint = write_checkpoint(
            self.config.output,
            name,
            self.model.state_dict(),
            self._sidecar(position),
            {**tensors, **rng_tensors()},
            state,
        )
        run_files.write_metrics(self.config.output, self.rows)

    def _sidecar(self, position: Position) -> dict[str, Any]:
        network = self.config.network
        complete = position.stage == 2 and position.epoch == self.config.stage2_epochs
        return {
            "network": network.to_dict(),
            "joint_names": list(contract.JOINT_NAMES),
            "resolution": {
                "width_px": network.image_width_px,
                "height_px": network.image_height_px,
            },
            "normalization": self.normalization.to_dict(),
            "progress": {
                **position.to_dict(),
                "stage1_epochs": self.config.stage1_epochs,
                "stage2_epochs": self.config.stage2_epochs,
                "complete": complete,
            },
            "conditions": asdict(self.config.conditions),
            TRAINED_CONDITIONS_KEY: self._trained_conditions,
            TRAINING_CAMERA_KEY: self.camera.to_dict(),
            "episodes": {
                "train": list(self.train.episode_names),
                "validation": list(self.validation.episode_names),
            },
        }

    def _load(
        self, checkpoint: Path
    ) -> tuple[Position, EpochTally, dict[str, torch.Tensor], dict[str, Any]]:
        weights, sidecar = read_model(checkpoint)
        if sidecar["episodes"] != self._sidecar(Position(1, 0, 0))["episodes"]:
            raise TrainingInputError(
                f"{checkpoint}: the run was trained on other episodes than "
                f"{self.config.recordings} holds now; start a new run with --output"
            )
        state_tensors, state = read_train_state(checkpoint)
        if state["world_size"] != self.processes.world_size:
            raise TrainingInputError(
                f"{checkpoint}: written by {state['world_size']} processes; resume with the same "
                f"number (this is {self.processes.world_size})"
            )
        self.model.load_state_dict(weights)
        restore_rng(state_tensors)
        self.rows = state["rows"]
        return Position(**state["position"]), EpochTally(**state["tally"]), state_tensors, state

    def _take_attention(self, checkpoint: Path) -> None:
        """f1's weights from another run's checkpoint, which must have finished stage 1,
        have f1's shape and have been trained on this run's training episodes (else its
        validation is not held out)."""
        weights, sidecar = read_model(checkpoint)
        progress = sidecar["progress"]
        if progress["stage"] == 1 and progress["epoch"] < progress["stage1_epochs"]:
            raise TrainingInputError(
                f"{checkpoint}: its stage 1 stopped at epoch {progress['epoch']} of "
                f"{progress['stage1_epochs']}; finish that run with --resume first"
            )
        ours = json.loads(json.dumps(self._sidecar(Position(1, 0, 0))))
        differing = [
            key for key in F1_SHAPE_KEYS if sidecar["network"].get(key) != ours["network"][key]
        ]
        if differing:
            raise TrainingInputError(
                f"{checkpoint}: its f1 has another {', '.join(differing)} than this run; give "
                "the --resolution and --widths it was trained with"
            )
        if sidecar["episodes"] != ours["episodes"]:
            raise TrainingInputError(
                f"{checkpoint}: its f1 was trained and validated on other episodes than this "
                "run's; give the recordings, conditions, --seed and --validation-fraction it "
                "was trained with"
            )
        self.model.attention.load_state_dict(
            {
                key.removeprefix(ATTENTION_PREFIX): value
                for key, value in weights.items()
                if key.startswith(ATTENTION_PREFIX)
            }
        )

    def _finish(self) -> RunResult:
        logits, centroids, quality = validation_attention(
            self.model.attention, self.validation, self.config, self.device
        )
        if self.processes.is_main:
            run_dir = self.config.output
            (run_dir / QUALITY_JSON).write_text(json.dumps(asdict(quality), indent=2))
            shown = _overlay_choice(self.validation)
            if len(shown):
                run_files.plot_attention(
                    run_dir,
                    self.validation.images[self.validation.labeled_frames[shown]],
                    logits[shown],
                    [self.validation.boxes_norm[i] for i in shown.tolist()],
                    centroids[shown],
                )
            run_files.write_metrics(run_dir, self.rows)
            run_files.plot_loss_curves(run_dir, self.rows)
        return RunResult(self.config.output, self.checkpoint, self.rows, quality)


def _overlay_choice(split: SplitSamples) -> torch.Tensor:
    count = len(split.labeled_frames)
    return torch.linspace(0, count - 1, min(OVERLAY_FRAMES, count)).round().long().unique()


def _sample_ends(
    config: TrainConfig, trajectories_rad: list[np.ndarray], camera: TrainingCamera
) -> list[int] | None:
    """Where each trajectory's stage-2 samples end: `config.stage2_hold_kept_s` into its
    final hold (the UR5e's kinematics); None to keep every frame."""
    if config.stage2_hold_kept_s is None:
        return None
    kept_frames = round(config.stage2_hold_kept_s * camera.camera_hz)
    return sample_end_frames(trajectories_rad, SpoonIK(), kept_frames)


def _retarget_region(config: TrainConfig) -> TableRegion:
    """The region of the virtual placements; a one-line error where it leaves the reach."""
    try:
        return TableRegion(config.stage2_retarget_radius_m, config.stage2_retarget_bearing_deg)
    except ValueError as error:
        raise TrainingInputError(
            f"--stage2-retarget-radius-m / --stage2-retarget-bearing-deg: {error}"
        ) from error


def _retargeted(
    episodes: list[Episode],
    camera: TrainingCamera,
    config: TrainConfig,
    region: TableRegion,
    show_progress: bool,
) -> list[RetargetedEpisode]:
    """The training episodes retargeted to `config.stage2_retargets` placements each over
    `region`, with a progress bar; none when it is 0."""
    if config.stage2_retargets == 0:
        return []
    retarget = RetargetConfig(
        config.stage2_retargets,
        region,
        nearest_margin_m=config.stage2_retarget_nearest_m,
        seed=config.seed,
    )
    # The bar shows after a second, so a recording refused at once leaves one line.
    with tqdm(
        total=len(episodes),
        desc="retargeting episodes",
        unit="episode",
        delay=1.0,
        disable=not show_progress,
    ) as bar:
        retargeted = retarget_episodes(
            episodes, camera, retarget, lambda done, _total: bar.update(done - bar.n)
        )
        bar.set_postfix(kept=f"{len(retargeted)}/{len(episodes) * config.stage2_retargets}")
    return retargeted


def _require_labels(folder: Path, episodes: list[Episode], train_episodes: list[Episode]) -> None:
    train_labeled = sum(len(episode.masks) for episode in train_episodes)
    if train_labeled == 0:
        labeled = sum(len(episode.masks) for episode in episodes)
        frames = sum(len(episode) for episode in episodes)
        raise TrainingInputError(
            f"{folder}: {labeled} of {frames} frames in {len(episodes)} recordings have bowl "
            f"labels ({train_labeled} in the training episodes); stage 1 needs bowl masks: "
            f"label them with `avil-label {folder}`"
        )
