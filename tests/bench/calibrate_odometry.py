"""Calibrate the walk's odometry against the simulator: the odometry_* factors of walk.toml.

    python tests/bench/calibrate_odometry.py [--quick] [--seconds 120] [--write] [--walk FILE]

Walks the default parameters (player/config/walk.toml, or --walk FILE, a candidate walk) through random
requests held 2 s each and fits, by least squares, the true motion to the executed walk's odometry terms
(MotionManager.totals, before calibration; player/motion/odometry.py), summed over 0.1 s steps in the robot
frame: station/training/odometry_fit.py, which the walk training's odometry check shares.
`--write` stores the factors in that walk file.

Figures: the odometry error per metre walked (the summed |modelled - true| (forward, left) displacement
over the 0.1 s steps, over the metres truly walked) with walk.toml's factors and with the fitted ones,
and their ratio; the same per 2 s request, as tests/bench/locomotion.py counts its odometry error (in-sample:
a fresh random walk errs more); beside them (not judged) the turn error per radian truly turned, likewise. Baseline, in
the same run: the fit. Goal: walk.toml is calibrated, its factors no worse than a fresh fit by more than
10 % (error_ratio_walk_toml_vs_fitted <= 1.1); a regression (the walk changed, the factors not re-fitted)
turns it red. --quick judges it too: 20 s is 200 steps for 10 factors, and a fit to fewer steps fits them
more closely (the ratio errs high, not low).
Results: tests/bench/results/calibrate_odometry.json (name -> {value, unit}).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from harness import Goal, finish, ratio, show  # first: puts the repository on sys.path

from player.motion.odometry import calibrated
from player.motion.walk_params import DEFAULT_PATH, load_walk_params, save_walk_params
from station.training.odometry_fit import STEP, fit_factors, random_walk, segment_error

GOAL_RATIO = 1.1  # walk.toml's error over the fitted factors' error, at most
GOALS = [
    Goal("error_ratio_walk_toml_vs_fitted", "<=", GOAL_RATIO, "walk.toml's odometry factors as good as a fresh fit"),
]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=120.0, help="simulated seconds of random walking")
    parser.add_argument("--quick", action="store_true", help="20 simulated seconds (make bench runs every script so)")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument(
        "--walk", type=Path, default=DEFAULT_PATH, help="the walk.toml to calibrate (default: the player's)"
    )
    parser.add_argument("--write", action="store_true", help="store the factors in the walk file")
    args = parser.parse_args()
    if args.quick:
        args.seconds = min(args.seconds, 20.0)
    params = load_walk_params(args.walk)
    walk = random_walk(params, args.seconds, args.seed)
    rows, y = walk.rows, walk.truths
    factors = fit_factors(rows, y)

    def modelled(f: dict[str, float]) -> np.ndarray:
        with_factors = params.replace(**f)
        return np.array([calibrated(r, with_factors) for r in rows])

    def error(f: dict[str, float]) -> float:
        model = modelled(f)
        return float(np.sum(np.hypot(*(model[:, :2] - y[:, :2]).T)) / np.sum(np.hypot(y[:, 0], y[:, 1])))

    def turn_error(f: dict[str, float]) -> float:
        return float(np.sum(np.abs(modelled(f)[:, 2] - y[:, 2])) / max(float(np.sum(np.abs(y[:, 2]))), 1e-12))

    now = {k: getattr(params, k) for k in factors}
    walked = float(np.sum(np.hypot(y[:, 0], y[:, 1])))
    figures: dict[str, dict[str, object]] = {
        "simulated_seconds": {"value": args.seconds, "unit": "s"},
        "steps": {"value": len(rows), "unit": f"steps of {STEP:g} s"},
        "walked": {"value": walked, "unit": "m"},
        "error_per_metre_walk_toml": {"value": error(now), "unit": "m/m"},
        "error_per_metre_fitted": {"value": error(factors), "unit": "m/m"},
        "error_ratio_walk_toml_vs_fitted": {"value": ratio(error(now), error(factors)), "unit": "ratio"},
        "segment_error_per_metre_walk_toml": {"value": segment_error(walk, params.replace(**now))[0], "unit": "m/m"},
        "segment_error_per_metre_fitted": {"value": segment_error(walk, params.replace(**factors))[0], "unit": "m/m"},
        "turn_error_per_radian_walk_toml": {"value": turn_error(now), "unit": "rad/rad"},
        "turn_error_per_radian_fitted": {"value": turn_error(factors), "unit": "rad/rad"},
    }
    figures |= {f"walk_toml_{k}": {"value": float(v), "unit": "factor"} for k, v in now.items()}
    figures |= {f"fitted_{k}": {"value": float(v), "unit": "factor"} for k, v in factors.items()}
    show(f"calibrate_odometry ({'quick, ' if args.quick else ''}{args.seconds:g} s of random walking)", figures)
    if args.write:
        save_walk_params(params.replace(**factors), args.walk)
        print(f"written to {args.walk}")
    return finish("calibrate_odometry", figures, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
