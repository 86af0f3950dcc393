"""`avil-contact-sheet`: render every scene condition into one PNG."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from collector.sim.contact_sheet import ContactSheetConfig, make_contact_sheet
from collector.sim.feeding_sim import SETTLE_S
from collector.sim.scene_config import CameraConfig


def parse_config(argv: list[str] | None = None) -> ContactSheetConfig:
    parser = argparse.ArgumentParser(
        prog="avil-contact-sheet",
        description="Render every bowl × food × position (and one distractor scene) to a PNG.",
    )
    parser.add_argument("--output", type=Path, default=Path("contact_sheet.png"))
    parser.add_argument("--width-px", type=int, default=CameraConfig.width_px)
    parser.add_argument("--height-px", type=int, default=CameraConfig.height_px)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--settle-s", type=float, default=SETTLE_S)
    args = parser.parse_args(argv)
    if args.width_px <= 0 or args.height_px <= 0:
        parser.error("--width-px and --height-px must be positive")
    return ContactSheetConfig(
        output=args.output,
        camera=CameraConfig(width_px=args.width_px, height_px=args.height_px),
        seed=args.seed,
        settle_s=args.settle_s,
    )


def main(argv: list[str] | None = None) -> int:
    config = parse_config(argv)
    try:
        path = make_contact_sheet(config)
    except (ValueError, OSError) as error:
        print(f"avil-contact-sheet: {error}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
