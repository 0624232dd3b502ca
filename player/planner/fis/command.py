"""`cerberus fis FILE.fis X1 X2 ...`: evaluate a .fis file once and print each output as name=value.

Exit status 0 on success, 2 for a broken file, a wrong number of inputs or an input that is not a
number (the message names the file and line, or the input). Inputs outside their range are used as
given, as MATLAB's evalfis does, with MATLAB's warning on stderr; --clip clips them to the range.
"""

from __future__ import annotations

import argparse
import math
import sys

from player.planner.fis.engine import DEFAULT_POINTS, FisEngine
from player.planner.fis.model import FisError
from player.planner.fis.parser import load_fis

USAGE_ERROR = 2  # exit status for a broken file or bad arguments (as argparse uses)


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Register the `fis` sub-command on `commands` (the sub-parsers of the cerberus command line)."""
    p = commands.add_parser("fis", help="evaluate a MATLAB .fis fuzzy inference system once",
                            description="Evaluate a .fis file for one set of inputs; prints name=value per output.")
    p.add_argument("file", help="the .fis file")
    p.add_argument("inputs", nargs="*", metavar="X", help="one value per input, in the file's order")
    p.add_argument("--points", type=int, default=DEFAULT_POINTS,
                   help=f"samples of each Mamdani output range (default {DEFAULT_POINTS}, as MATLAB)")
    p.add_argument("--clip", action="store_true", help="clip inputs to their ranges (MATLAB does not)")
    p.set_defaults(run=run_fis)


def run_fis(args: argparse.Namespace) -> int:
    """Evaluate and print; the exit status."""

    def fail(text: str) -> int:
        print(f"cerberus fis: {text}", file=sys.stderr)
        return USAGE_ERROR

    try:
        system = load_fis(args.file)
    except FisError as exc:
        return fail(str(exc))
    if args.points < 2:
        return fail(f"--points must be at least 2, got {args.points}")
    names = system.input_names
    if len(args.inputs) != len(names):
        return fail(f"{args.file} has {len(names)} inputs ({', '.join(names)}), got {len(args.inputs)} values")
    values = []
    for name, text in zip(names, args.inputs):
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            return fail(f"input {name}: {text!r} is not a finite number")
        values.append(value)
    engine = FisEngine(system, num_points=args.points, compiled=False)  # one evaluation: numba's import would cost more
    if not args.clip:
        for warning in engine.out_of_range(values):
            print(f"cerberus fis: warning: {warning}", file=sys.stderr)
    for name, value in zip(system.output_names, engine.evaluate(values, clip=args.clip)):
        print(f"{name}={float(value):.6g}")
    return 0
