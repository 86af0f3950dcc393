"""`avil-pipeline`: expert demos → verified masks → two-stage training → evaluation report.

avil-pipeline --output pipeline                              # the paper's setup, seed 0
avil-pipeline --output pipeline --seeds 0 1 2                # three trainings, one report
avil-pipeline --output region --region                       # demos over the table region
avil-pipeline --output lattice --region --region-layout lattice --episodes 48
avil-pipeline --output near --region --region-radius-m 0.34 0.62 --region-layout lattice \\
    --lattice-spacing-m 0.07 --episodes 83                    # the lattice, nearer the base too
avil-pipeline --output page --recordings recordings/page      # your own demos, no expert's
avil-pipeline --output quick --episodes 6 --labeled-frames 300 --epochs 5 --trials 1 \\
    --bowl TG --no-distractor-test                          # a five-minute tour
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from avil_model.config import RetargetRecipe, TrainConfig
from avil_model.errors import TrainingDiverged, TrainingInputError
from avil_model.evaluation.cli import add_grid_selection_arguments
from avil_model.evaluation.grid import GridSpec
from avil_model.evaluation.report import format_interval
from avil_model.pipeline.pipeline import PipelineConfig, run_pipeline
from collector.executor import ExecutorError
from collector.expert.region_arguments import add_region_arguments, region_from_arguments

EXIT_BAD_INPUT = 2


def parse_config(argv: Sequence[str] | None = None) -> PipelineConfig:
    defaults = PipelineConfig()
    train_defaults = TrainConfig(recordings=Path())
    near_m, far_m = train_defaults.stage2_retarget_radius_m
    from_deg, to_deg = train_defaults.stage2_retarget_bearing_deg
    recipe = RetargetRecipe()
    parser = argparse.ArgumentParser(
        prog="avil-pipeline",
        description=__doc__.split("\n")[0],
    )
    parser.add_argument(
        "--output",
        type=Path,
        default=defaults.output,
        help="folder every step writes into (default: %(default)s)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=defaults.episodes,
        help="scripted-expert demos, TG bowl and granular food, at P1-P3 or over the region with "
        "--region (default: %(default)s)",
    )
    parser.add_argument(
        "--labeled-frames",
        type=int,
        default=defaults.labeled_frames,
        help="frames pre-annotated and verified, spread over the demos (default: %(default)s)",
    )
    parser.add_argument(
        "--epochs",
        type=int,
        default=train_defaults.stage1_epochs,
        help="epochs of each training stage (default: %(default)s)",
    )
    parser.add_argument(
        "--trials",
        type=int,
        default=GridSpec.trials,
        help="evaluation trials per condition (default: %(default)s)",
    )
    add_grid_selection_arguments(parser)
    parser.add_argument(
        "--workers",
        type=int,
        default=defaults.workers,
        help="evaluation worker processes (default: %(default)s)",
    )
    parser.add_argument(
        "--no-clutter",
        dest="clutter",
        action="store_false",
        help="train f1 without the random shapes pasted beside the bowl "
        "(avil-train --no-clutter) (default: with them)",
    )
    parser.add_argument(
        "--retargets",
        type=int,
        default=train_defaults.stage2_retargets,
        metavar="N",
        help="stage 2 also trains on each demo moved by IK to N virtual bowl placements, "
        f"{near_m:g}-{far_m:g} m from the base at bearings {from_deg:g}-{to_deg:g} deg, each "
        f"reached from the demos within {recipe.nearest_margin_m:g} m of the nearest one, "
        f"with the first {recipe.hold_kept_s:g} s of each final hold (avil-train "
        f"--stage2-retargets N --stage2-retarget-nearest-m {recipe.nearest_margin_m:g} "
        f"--stage2-hold-kept-s {recipe.hold_kept_s:g}); its epochs are then --epochs / "
        "(N + 1), as many batches as without (default: %(default)s, none)",
    )
    parser.add_argument(
        "--device",
        default=train_defaults.device,
        help="torch device for training (default: %(default)s)",
    )
    parser.add_argument(
        "--threads",
        type=int,
        help="torch CPU threads for training (default: chosen from the cores and the load)",
    )
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="*",
        default=list(defaults.seeds),
        metavar="SEED",
        help="one pipeline per seed (demos, training, trials) in OUTPUT/seed-N/, then one "
        "report over them (default: %(default)s)",
    )
    add_region_arguments(parser, defaults.region_layout, defaults.lattice_spacing_m)
    parser.add_argument(
        "--recordings",
        type=Path,
        metavar="FOLDER",
        help="train on the recordings in FOLDER (from avil-collect, say) instead of making "
        "expert demos (--episodes is then unused)",
    )
    parser.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run the evaluation's trials on a Ray cluster: auto or HEAD:PORT",
    )
    args = parser.parse_args(argv)
    if args.retargets < 0:
        raise ValueError(f"--retargets must be >= 0, got {args.retargets}")
    train = TrainConfig(
        recordings=Path(),
        stage1_epochs=args.epochs,
        stage2_epochs=args.epochs,
        device=args.device,
        threads=args.threads,
        clutter=args.clutter,
    )
    if args.retargets:
        train = RetargetRecipe(args.retargets).applied_to(train)
    return PipelineConfig(
        output=args.output,
        episodes=args.episodes,
        region=region_from_arguments(args),
        region_layout=args.region_layout,
        lattice_spacing_m=args.lattice_spacing_m,
        ray_address=args.ray,
        recordings=args.recordings,
        labeled_frames=args.labeled_frames,
        train=train,
        grid=GridSpec(
            bowls=tuple(args.bowl),
            foods=tuple(args.food),
            positions=tuple(args.position),
            trials=args.trials,
            distractor_test=not args.no_distractor_test,
        ),
        workers=args.workers,
        seeds=tuple(args.seeds),
    )


def main(argv: Sequence[str] | None = None) -> int:
    try:
        record = run_pipeline(parse_config(argv))
    except (TrainingInputError, TrainingDiverged, ExecutorError, ValueError, OSError) as error:
        print(f"avil-pipeline: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for seed_record in record["seeds"]:
        for step, seconds in seed_record["timings_s"].items():
            print(f"seed {seed_record['seed']}, {step}: {seconds / 60:.1f} min")
    for method, interval in record["mean_score"].items():
        print(f"{method}: mean success {format_interval(interval)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
