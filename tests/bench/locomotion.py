"""Locomotion benchmark: every gait x locus with the default walk parameters, in the simulator.

    python tests/bench/locomotion.py [--quick] [--jobs 2] [--default-only] [--walk FILE]

Per gait x locus (the other parameters as in player/config/walk.toml, or --walk FILE, a candidate walk):
- forward, sideways and turn: the mean speed over the last part of a walk at the engine's maximum request;
- drift: while walking forward, sideways deviation (m) and heading change (rad) per metre walked;
- random walk: 60 s (quick: 15 s) of random requests, each held 2 s, from a fresh simulator: falls (the
  robot is put back on its feet after each) and the odometry error, |odometry displacement - true
  displacement| summed over the 2 s segments, per metre truly walked. Every gait x locus walks it at seed
  1; the default trot + hermite at each of ODOMETRY_SEEDS too, as the error swings by seed (0.09 to 0.19
  for one walk at seeds 1-4 before issue 13's odometry model): its judged odometry error is the median over
  those seeds, its spread printed beside it, and its falls are summed over them.
Goals: the default trot with the hermite locus walks >= 0.30 m/s forward (issue 13) with no falls at any
seed, and its median odometry error is < 10 % of the distance. All three are simulated figures (the machine
does not move them). --quick judges speed and falls (a fall in 15 s is a fall) at seed 1 only, not the
odometry error: 15 s of random walking is about 2 m in 7 segments, too little to tell 9 % from 11 %.
Baseline in the same run: the rectangular locus (and trapezoidal, half-ellipse) at equal other parameters;
the report's claim (Sec. 6.3.1) is that hermite beats them, so the ratios hermite / other are printed per
gait (median over gaits too) and recorded; they are not a goal of this project.
Results: tests/bench/results/locomotion.json (name -> {value, unit}).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from harness import Goal, finish, spread  # first: puts the repository on sys.path

from player.motion.gaits import GAITS
from player.motion.loci import LOCI
from player.motion.walk_params import DEFAULT_PATH, WalkParams, load_walk_params
from protocol.angles import wrap
from station.motion_run import Displacement, MotionRun, displacement

GOAL_SPEED = 0.30  # m/s, default trot + hermite (issue 13)
GOAL_ODOMETRY = 0.10  # m/m, odometry error per metre walked
GOALS = [
    Goal("trot_hermite_forward", ">=", GOAL_SPEED, "default trot + hermite forward speed, m/s"),
    Goal("trot_hermite_falls", "==", 0, "default trot + hermite falls in the random walks, all seeds"),
    Goal(
        "trot_hermite_odometry_error",
        "<",
        GOAL_ODOMETRY,
        "default trot + hermite odometry error, median over the seeds, m/m",
        quick=False,
        why_not_quick="15 s of random walking (about 2 m) is too little to judge an error near 10 %",
    ),
]
SEGMENT = 2.0  # s, one random request
DEFAULT = ("trot", "hermite")  # walk.toml's gait and locus
ODOMETRY_SEEDS = (1, 2, 3, 4, 5)  # the default walk's random walks (full run; --quick: the first only)


def pose(trial: MotionRun) -> tuple[float, float, float]:
    t = trial.truth().robot
    return t.x, t.y, t.theta


def measure(gait: str, locus: str, quick: bool, seed: int = 1, walk: Path = DEFAULT_PATH) -> dict[str, float]:
    """The speeds and drift of one gait x locus (the other parameters from `walk`), and its random walk at `seed`."""
    params = load_walk_params(walk).replace(gait=gait, locus=locus)
    ramp, hold = (1.0, 3.0) if quick else (1.5, 6.0)
    out: dict[str, float] = {}
    started = time.perf_counter()
    with MotionRun(params, seed=seed) as trial:
        for name, request in (
            ("forward", (params.max_forward, 0.0, 0.0)),
            ("sideways", (0.0, params.max_left, 0.0)),
            ("turn", (0.0, 0.0, params.max_turn)),
        ):
            trial.place(-1.0, 0.0, 0.0)
            trial.walk(ramp, *request)
            x0, y0, th0 = pose(trial)
            turned = 0.0  # rad, summed over short steps: a fast turn goes round more than once
            for _ in range(round(hold / 0.5)):
                before = pose(trial)[2]
                trial.walk(0.5, *request)
                turned += wrap(pose(trial)[2] - before)
            d = displacement(x0, y0, th0, *pose(trial))
            d = Displacement(d.forward, d.left, turned)
            if name == "forward":
                out["forward"] = d.forward / hold
                out["drift_sideways"] = d.left / max(d.forward, 1e-6)
                out["drift_heading"] = d.turn / max(d.forward, 1e-6)
            elif name == "sideways":
                out["sideways"] = d.left / hold
            else:
                out["turn"] = d.turn / hold
    out |= random_walk(params, quick, seed)
    out["wall_s"] = time.perf_counter() - started
    return out


def random_walk(params: WalkParams, quick: bool, seed: int) -> dict[str, float]:
    """Falls and odometry error in 60 s (quick: 15 s) of random requests at `seed`, from a fresh simulator."""
    random_seconds = 15.0 if quick else 60.0
    out: dict[str, float] = {}
    with MotionRun(params, seed=seed) as trial:
        rng = np.random.default_rng(seed)
        trial.place(-1.0, 0.0, 0.0)
        falls_before = trial.falls
        error = walked = 0.0
        t = 0.0
        while t < random_seconds:
            request = (
                float(rng.uniform(-1, 1) * params.max_forward),
                float(rng.uniform(-1, 1) * params.max_left),
                float(rng.uniform(-1, 1) * params.max_turn),
            )
            start_truth, o = pose(trial), trial.motion.odometry
            start_odo = (o.x, o.y, o.theta)
            upright = trial.walk(SEGMENT, *request)
            truth = displacement(*start_truth, *pose(trial))
            o = trial.motion.odometry
            odo = displacement(*start_odo, o.x, o.y, o.theta)
            if upright:
                error += math.hypot(odo.forward - truth.forward, odo.left - truth.left)
                walked += truth.distance
            else:
                trial.place(*_inside(pose(trial)))  # put it back on its feet where it fell
            x, y, _ = pose(trial)
            if abs(x) > 2.3 or abs(y) > 1.6:
                trial.place(0.0, 0.0, float(rng.uniform(-math.pi, math.pi)))  # keep it on the carpet
            t += SEGMENT
        out["falls"] = float(trial.falls - falls_before)
        out["odometry_error"] = error / walked if walked > 0 else math.nan
        out["random_metres"] = walked
    return out


def _inside(p: tuple[float, float, float]) -> tuple[float, float, float]:
    return max(-2.3, min(2.3, p[0])), max(-1.6, min(1.6, p[1])), p[2]


def _job(args: tuple[str, str, bool, Path]) -> tuple[str, str, dict[str, float]]:
    gait, locus, quick, walk = args
    return gait, locus, measure(gait, locus, quick, seed=ODOMETRY_SEEDS[0], walk=walk)


def _random_job(args: tuple[bool, int, Path]) -> tuple[int, dict[str, float]]:
    quick, seed, walk = args
    gait, locus = DEFAULT
    return seed, random_walk(load_walk_params(walk).replace(gait=gait, locus=locus), quick, seed)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--quick", action="store_true", help="shorter runs, trot with every locus and hermite with every gait"
    )
    parser.add_argument("--jobs", type=int, default=2, help="processes (one simulator each)")
    parser.add_argument(
        "--default-only", action="store_true", help="the default trot + hermite alone (checking a new walk.toml)"
    )
    parser.add_argument(
        "--walk", type=Path, default=DEFAULT_PATH, help="the walk.toml to judge (default: the player's)"
    )
    args = parser.parse_args()
    if args.default_only:
        combos = [DEFAULT]
    elif args.quick:
        combos = sorted({("trot", locus) for locus in LOCI} | {(gait, "hermite") for gait in GAITS})
    else:
        combos = [(gait, locus) for gait in GAITS for locus in LOCI]
    started = time.perf_counter()
    more_seeds = () if args.quick else ODOMETRY_SEEDS[1:]
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        seeded = pool.map(_random_job, [(args.quick, seed, args.walk) for seed in more_seeds])
        results = {(g, lc): r for g, lc, r in pool.map(_job, [(g, lc, args.quick, args.walk) for g, lc in combos])}
        walks = {ODOMETRY_SEEDS[0]: results[DEFAULT]} | dict(seeded)
    print(
        f"{'gait':6s} {'locus':13s} {'fwd m/s':>8s} {'side m/s':>8s} {'turn r/s':>8s} {'drift m/m':>9s} "
        f"{'drift r/m':>9s} {'falls':>5s} {'odo err':>7s} {'metres':>6s}"
    )
    figures: dict[str, dict[str, float | str]] = {}
    for (gait, locus), r in results.items():
        cells = [f"{r[k]:8.3f}" for k in ("forward", "sideways", "turn")]
        cells += [f"{r[k]:9.3f}" for k in ("drift_sideways", "drift_heading")]
        cells += [f"{r['falls']:5.0f}", f"{r['odometry_error']:7.3f}", f"{r['random_metres']:6.1f}"]
        print(f"{gait:6s} {locus:13s} " + " ".join(cells))
        for key, unit in (
            ("forward", "m/s"),
            ("sideways", "m/s"),
            ("turn", "rad/s"),
            ("drift_sideways", "m/m"),
            ("drift_heading", "rad/m"),
            ("falls", "falls"),
            ("odometry_error", "m/m"),
        ):
            figures[f"{gait}_{locus}_{key}"] = {"value": r[key], "unit": unit}
    # The default walk's random walks at every seed: its judged odometry error is their median, its falls their sum.
    name = "_".join(DEFAULT)
    print(
        f"\n{name} random walks: "
        + ", ".join(
            f"seed {seed}: {r['odometry_error']:.3f} m/m over {r['random_metres']:.1f} m, {r['falls']:.0f} falls"
            for seed, r in sorted(walks.items())
        )
    )
    figures |= spread(f"{name}_odometry_error", [r["odometry_error"] for r in walks.values()], "m/m")
    figures[f"{name}_falls"] = {"value": sum(r["falls"] for r in walks.values()), "unit": "falls"}
    for seed, r in sorted(walks.items()):
        figures[f"{name}_odometry_error_seed_{seed}"] = {"value": r["odometry_error"], "unit": "m/m"}
    print(
        f"{name} odometry error: median {figures[f'{name}_odometry_error']['value']:.3f} over seeds "
        f"{', '.join(map(str, sorted(walks)))} ({figures[f'{name}_odometry_error_min']['value']:.3f} .. "
        f"{figures[f'{name}_odometry_error_max']['value']:.3f}); falls {figures[f'{name}_falls']['value']:.0f}"
    )
    # The report's claim: hermite beats the other loci at equal other parameters.
    print("\nhermite / other locus, forward speed (ratio > 1: hermite faster):")
    for other in ("rectangular", "trapezoidal", "half_ellipse"):
        ratios = [
            results[(g, "hermite")]["forward"] / results[(g, other)]["forward"]
            for g in GAITS
            if (g, other) in results and (g, "hermite") in results and results[(g, other)]["forward"] > 1e-3
        ]
        if ratios:
            med = statistics.median(ratios)
            each = ", ".join(f"{x:.2f}" for x in ratios)
            print(f"  vs {other:13s}: median {med:.2f} over {len(ratios)} gaits ({each})")
            figures[f"hermite_vs_{other}_forward_ratio_median"] = {"value": med, "unit": "ratio"}
    print(f"walk {args.walk}; wall time {time.perf_counter() - started:.0f} s")
    return finish("locomotion", figures, GOALS, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
