"""`avil-train recordings/`: train the AVIL network's two stages into a run folder.

avil-train recordings/ --output runs/tg --bowl TG --food granular
avil-train recordings/ --output runs/tg --bowl TG --food granular --resume
avil-train recordings/ --output runs/head --bowl TG --food granular --stage1-from runs/tg/checkpoint
torchrun --standalone --nproc_per_node 2 -m avil_model.training.cli recordings/ --output runs/ddp
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from avil_model.config import ConditionFilter, NetworkConfig, TrainConfig
from avil_model.data.final_hold import FINAL_HOLD_RADIUS_M
from avil_model.errors import TrainingDiverged, TrainingInputError
from avil_model.training.train import train
from collector.recording import contract

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 1
EXIT_INTERRUPTED = 130


class _OneLineErrorParser(argparse.ArgumentParser):
    """Bad options are one line on stderr and exit code 2, without the usage block."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see --help)\n")


def parse_config(argv: Sequence[str] | None = None) -> TrainConfig:
    defaults, network = TrainConfig(recordings=Path()), NetworkConfig()
    parser = _OneLineErrorParser(
        prog="avil-train",
        description=__doc__.split("\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("recordings", type=Path, help="folder of labeled *.mcap recordings")
    parser.add_argument("--output", type=Path, default=defaults.output, help="run folder")
    parser.add_argument(
        "--epochs", type=int, help="epochs of both stages (overrides the two below)"
    )
    parser.add_argument(
        "--stage1-epochs",
        type=int,
        default=defaults.stage1_epochs,
        help="epochs of stage 1 (f1, the attention, on the labeled masks)",
    )
    parser.add_argument(
        "--stage2-epochs",
        type=int,
        default=defaults.stage2_epochs,
        help="epochs of stage 2 (the head, f2-f4, on the joint trajectories)",
    )
    parser.add_argument(
        "--resolution",
        default=f"{network.image_width_px}x{network.image_height_px}",
        help="training image WIDTHxHEIGHT in px",
    )
    parser.add_argument(
        "--widths", default=",".join(map(str, network.conv_widths)), help="f1's 4 conv widths"
    )
    parser.add_argument(
        "--batch-size", type=int, default=defaults.batch_size, help="samples per batch, both stages"
    )
    parser.add_argument(
        "--stage1-lr", type=float, default=defaults.stage1_lr, help="stage 1's Adam learning rate"
    )
    parser.add_argument(
        "--stage2-lr", type=float, default=defaults.stage2_lr, help="stage 2's Adam learning rate"
    )
    parser.add_argument(
        "--stage2-joint-noise-rad",
        type=float,
        default=defaults.stage2_joint_noise_rad,
        help="std of the random offset added to each stage-2 joint history (0: none)",
    )
    parser.add_argument(
        "--stage2-correction-frames",
        type=float,
        default=defaults.stage2_correction_frames,
        help="frames over which the stage-2 targets undo that offset (e-folding)",
    )
    parser.add_argument(
        "--stage2-slowed-fraction",
        type=float,
        default=defaults.stage2_slowed_fraction,
        help="share of stage-2 joint histories slowed towards a standstill (0: none)",
    )
    parser.add_argument(
        "--stage2-retargets",
        type=int,
        default=defaults.stage2_retargets,
        help="also train stage 2 on each training episode moved by IK to this many virtual bowl "
        "placements, uniform over the region below (0: none; needs simulated recordings)",
    )
    parser.add_argument(
        "--stage2-retarget-nearest-m",
        type=float,
        default=defaults.stage2_retarget_nearest_m,
        metavar="M",
        help="reach each virtual bowl only from the demos whose bowl stood within M metres of "
        "the demo bowl nearest it; default: from every demo",
    )
    parser.add_argument(
        "--stage2-hold-kept-s",
        type=float,
        default=defaults.stage2_hold_kept_s,
        metavar="S",
        help="train stage 2 on at most this many seconds of each demo's final hold above the "
        f"bowl (the spoon within {FINAL_HOLD_RADIUS_M * 100:g} cm of where it ends); default: "
        "all of it",
    )
    for extent, ends, default, meaning in (
        ("radius-m", ("NEAR", "FAR"), defaults.stage2_retarget_radius_m, "distance from the "
         "robot base, metres"),
        ("bearing-deg", ("FROM", "TO"), defaults.stage2_retarget_bearing_deg, "bearing, degrees "
         "from +x towards +y"),
    ):  # fmt: skip
        parser.add_argument(
            f"--stage2-retarget-{extent}",
            type=float,
            nargs=2,
            metavar=ends,
            default=default,
            help=f"the virtual placements' {meaning}",
        )
    parser.add_argument("--device", default=defaults.device, help="auto, cpu, cuda or cuda:N")
    parser.add_argument("--bf16", action="store_true", help="bfloat16 autocast for f1")
    parser.add_argument(
        "--threads",
        type=int,
        help="torch CPU threads per process (default: cores / processes, or 1 when the "
        "machine is already busy: there 1 thread is many times faster)",
    )
    for name in contract.CONDITION_KEYS:
        parser.add_argument(f"--{name}", action="append", default=[], help=f"train on this {name}")
    parser.add_argument("--verified-only", action="store_true", help="only verified labels")
    parser.add_argument(
        "--no-augment",
        action="store_true",
        help="train f1 on the frames as recorded (default: random zoom, clutter, bowl paint and "
        "colours)",
    )
    parser.add_argument(
        "--no-clutter",
        dest="clutter",
        action="store_false",
        help="train f1 without the random shapes pasted beside the bowl, which make it leave "
        "props on the table dark; without them it lights them like the bowl (clutter on by "
        "default: %(default)s)",
    )
    parser.add_argument(
        "--validation-fraction",
        type=float,
        default=defaults.validation_fraction,
        help="share of the episodes held out for validation (whole episodes)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=defaults.seed,
        help="seed of the split, the init and the batches",
    )
    parser.add_argument(
        "--checkpoint-every-steps",
        type=int,
        default=0,
        help="also save a resumable checkpoint every N optimizer steps (0: at each epoch's end "
        "only)",
    )
    parser.add_argument("--resume", action="store_true", help="continue the run in --output")
    parser.add_argument(
        "--stage1-from",
        type=Path,
        help="take f1 from this checkpoint (e.g. runs/tg/checkpoint, trained on the same "
        "episodes) and train stage 2 only",
    )
    args = parser.parse_args(argv)
    try:
        width_px, height_px = (int(value) for value in args.resolution.lower().split("x"))
        widths = tuple(int(value) for value in args.widths.split(","))
    except ValueError:
        parser.error(f"--resolution WIDTHxHEIGHT and --widths A,B,C,D: got {args.resolution}")
    try:
        return TrainConfig(
            recordings=args.recordings,
            output=args.output,
            network=NetworkConfig(
                image_width_px=width_px, image_height_px=height_px, conv_widths=widths
            ),
            conditions=ConditionFilter(tuple(args.bowl), tuple(args.food), tuple(args.position)),
            stage1_epochs=args.stage1_epochs if args.epochs is None else args.epochs,
            stage2_epochs=args.stage2_epochs if args.epochs is None else args.epochs,
            batch_size=args.batch_size,
            stage1_lr=args.stage1_lr,
            stage2_lr=args.stage2_lr,
            stage2_joint_noise_rad=args.stage2_joint_noise_rad,
            stage2_correction_frames=args.stage2_correction_frames,
            stage2_slowed_fraction=args.stage2_slowed_fraction,
            stage2_retargets=args.stage2_retargets,
            stage2_retarget_radius_m=tuple(args.stage2_retarget_radius_m),
            stage2_retarget_bearing_deg=tuple(args.stage2_retarget_bearing_deg),
            stage2_retarget_nearest_m=args.stage2_retarget_nearest_m,
            stage2_hold_kept_s=args.stage2_hold_kept_s,
            validation_fraction=args.validation_fraction,
            verified_only=args.verified_only,
            augment=not args.no_augment,
            clutter=args.clutter,
            seed=args.seed,
            device=args.device,
            bf16=args.bf16,
            threads=args.threads,
            checkpoint_every_steps=args.checkpoint_every_steps,
            resume=args.resume,
            stage1_from=args.stage1_from,
        )
    except (TypeError, ValueError) as error:
        parser.error(str(error))


def main(argv: Sequence[str] | None = None) -> int:
    config = parse_config(argv)
    try:
        result = train(config)
    except TrainingInputError as error:
        return _fail(f"avil-train: error: {error}", EXIT_BAD_INPUT)
    except TrainingDiverged as error:
        return _fail(f"avil-train: {error}", EXIT_DIVERGED)
    except KeyboardInterrupt:
        return _fail(
            f"avil-train: interrupted; continue with --resume ({config.output})", EXIT_INTERRUPTED
        )
    quality = result.quality
    if _is_main_process():
        print(
            f"avil-train: {result.checkpoint} written; validation attention: centroid in box "
            f"{quality.centroid_in_box:.1%} of {quality.frames} frames, "
            f"mask IoU {quality.mask_iou:.3f}"
        )
    return 0


def _fail(message: str, code: int) -> int:
    if _is_main_process():
        print(message, file=sys.stderr)
    return code


def _is_main_process() -> bool:
    return os.environ.get("RANK", "0") == "0"


if __name__ == "__main__":
    sys.exit(main())
