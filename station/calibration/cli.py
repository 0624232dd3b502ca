"""`cerberus colour-table ...`: train a colour table from the simulator (and painted masks), check a table file.

cerberus colour-table train [--frames N] [--test-frames M] [--samples 20000] [--out FILE] [--no-radius]
                            [--mask IMAGE.png ...] [--seed S] [--distortion D] [--noise SIGMA]
cerberus colour-table check FILE
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from player.vision.colour_table import DEFAULT_TABLE_PATH, RADIUS_LEVELS, ColourTable, ColourTableError
from player.vision.grnn import CONFIG_PATH, ColourSamples, GrnnConfigError, GrnnParams
from sim.config import SimConfig, SimConfigError
from station.calibration.masks import MaskError, samples_from_files
from station.calibration.samples import SimFrameSource
from station.calibration.training import DEFAULT_SAMPLES, calibrate

TEST_SEED_OFFSET = 1000  # held-out frames come from a simulator seeded seed + this: other poses, other noise


def _at_least(lowest: int):  # noqa: ANN202 - an argparse type
    def parse(text: str) -> int:
        value = int(text)
        if value < lowest:
            raise argparse.ArgumentTypeError(f"must be at least {lowest}, got {value}")
        return value

    return parse


def _bar(what: str, done: int, total: int) -> None:
    """Progress on stderr: rewritten in place on a terminal, else a line every tenth."""
    if sys.stderr.isatty():
        print(f"\r{what}: {done}/{total}", end="" if done < total else "\n", file=sys.stderr, flush=True)
    elif done == total or done % max(total // 10, 1) == 0:
        print(f"{what}: {done}/{total}", file=sys.stderr, flush=True)


def train(args: argparse.Namespace) -> int:
    """Render labelled frames at random poses, train the GRNN, report held-out accuracy, write the table."""
    try:
        params = GrnnParams.load(args.config)
        extra = ColourSamples.concat([samples_from_files(m) for m in args.mask]) if args.mask else None
        SimConfig(distortion=args.distortion, noise_sigma=args.noise)  # checked before any rendering
    except (GrnnConfigError, MaskError, SimConfigError) as exc:
        print(f"cerberus colour-table: {exc}", file=sys.stderr)
        return 2
    started = time.perf_counter()
    sim = {"distortion": args.distortion, "noise_sigma": args.noise}
    with SimFrameSource(args.seed, **sim) as source:
        train_frames = source.frames(args.frames, lambda d, t: _bar("rendering training frames", d, t))
    with SimFrameSource(args.seed + TEST_SEED_OFFSET, **sim) as source:
        test_frames = source.frames(args.test_frames, lambda d, t: _bar("rendering held-out frames", d, t))
    levels = 1 if args.no_radius else RADIUS_LEVELS
    result = calibrate(train_frames, test_frames, args.samples, params, levels, extra=extra, seed=args.seed)
    print(
        f"trained on {result.samples} samples in {result.train_seconds:.2f} s "
        f"({len(train_frames)} frames{f', {len(extra)} painted pixels' if extra else ''}); "
        f"table {result.table.describe()}"
    )
    print(f"held-out frames: {len(test_frames)} (seed {args.seed + TEST_SEED_OFFSET})")
    print(result.confusion.text())
    try:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        result.table.save(args.out)
    except OSError as exc:
        print(f"cerberus colour-table: cannot write {args.out}: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {args.out} ({time.perf_counter() - started:.1f} s in all)")
    return 0


def check(args: argparse.Namespace) -> int:
    """Load a table file and say what it holds, or what is wrong with it."""
    try:
        table = ColourTable.load(args.file)
    except ColourTableError as exc:
        print(f"cerberus colour-table: {exc}", file=sys.stderr)
        return 1
    print(f"{args.file}: {table.describe()}")
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add `colour-table` with its own sub-commands to the cerberus command line."""
    parser = commands.add_parser("colour-table", help="train or check a GRNN colour table (report 3.1)")
    sub = parser.add_subparsers(dest="colour_table_command", required=True, metavar="ACTION")
    p = sub.add_parser("train", help="train a colour table from simulator frames (and painted masks)")
    p.add_argument("--frames", type=_at_least(1), default=60, help="training frames to render (default 60)")
    p.add_argument("--test-frames", type=_at_least(0), default=30, help="held-out frames for the accuracy (default 30)")
    p.add_argument("--samples", type=_at_least(1), default=DEFAULT_SAMPLES, help="training samples (default 20000)")
    p.add_argument("--out", type=Path, default=DEFAULT_TABLE_PATH, help=f"table file (default {DEFAULT_TABLE_PATH})")
    p.add_argument("--no-radius", action="store_true", help="one radius level: the table without the radius input")
    p.add_argument(
        "--mask",
        action="append",
        default=[],
        metavar="IMAGE",
        help="a camera image PNG whose painted IMAGE.mask.png adds samples (repeatable)",
    )
    p.add_argument("--config", type=Path, default=CONFIG_PATH, help="GRNN parameters (TOML)")
    p.add_argument("--seed", type=int, default=0, help="simulator seed of the training frames")
    p.add_argument("--distortion", type=float, default=1.0, help="radial colour distortion strength (sim default 1)")
    p.add_argument("--noise", type=float, default=2.0, help="sensor noise sigma, image levels (sim default 2)")
    p.set_defaults(run=train)
    c = sub.add_parser("check", help="check a colour table file's header and checksum")
    c.add_argument("file", type=Path)
    c.set_defaults(run=check)
