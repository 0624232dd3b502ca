"""Kicks from where the planner kicks: how far and how straight each kick sends the ball, new against old.

    python tests/bench/kicks.py [--quick] [--runs 8] [--only KICK] [--camera] [--workers 2] [--seed 0]

A run is a KickTrial (station/kick_trial.py) from one of its kick_starts: the robot somewhere in our half, roughly
facing the far goal, the ball against its chest (shifted up to BALL_JITTER either way), as the planner leaves it
after grab, align to goal or dribble; one second of dribbling (the walk running, the ball pressed on), then the
planner's kick action (player/planner/actions/kick_ball.py) runs alone until it halts, and the ball rolls out. The
whole player runs; its percepts come from the simulator's sensor model (camera off), or with --camera from the
camera image and vision, as in a game. The truth judges.

Rows, per kick, in the same run:
- shipped: the keyframes in player/config/actions/ and the set-up their `ball` line asks for (the kick
  action walks the ball there first);
- baseline: the kick as it was before the set-up (tests/bench/baseline_actions/NAME.txt where the
  keyframes changed since, else the shipped ones) played at once from the chest (kick_setup_time 0).
Figures per row: median ball travel (m, from where the ball lay when the kick itself began, after the set-up,
to where it stopped, or where it was ROLL_TIME later), median direction error (deg, |direction - intended|, the
direction in the robot's frame when the kick itself began: the set-up's turn is not the kick's), median aim error
(deg, the forward kick: |direction - the goal centre's direction from the ball|, in the field: the set-up turns to
the goal, which a start may face up to 0.6 rad off, and the kick's own pull, 2.8 deg right, counts here), median set-up
time (s) and the runs in which the robot fell. Goals (simulated, so the machine does not move them): the forward
kick's median travel >= 1 m, and its median aim error <= GOAL_AIM (6 deg: why, at GOAL_AIM).
The wall seconds a run takes are recorded as their median with the spread.

--quick: the forward kick only, 3 runs a row (about 10 s; the first 3 of the full run's starts), which
judges the goal too. Results: tests/bench/results/kicks.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import multiprocessing
import statistics
import sys
import time
from pathlib import Path

from harness import Goal, finish, ratio, spread  # first: puts the repository on sys.path

from player.motion.special_actions import load_action
from player.planner.params import PlannerParams
from protocol import field
from station.kick_trial import KickStart, KickTrial, kick_starts

BASELINE_DIR = Path(__file__).resolve().parent / "baseline_actions"
#: The kicks and the direction each is meant to send the ball (deg, CCW from the robot's forward).
KICKS = {"kick_forward": 0.0, "head_kick": 90.0, "kick_left": 90.0, "kick_right": -90.0}
GOAL_TRAVEL = 1.0  # m, the forward kick's median
#: deg, the forward kick's median aim error: the set-up's own aim tolerance (kick_setup_aim, 0.08 rad = 4.6 deg) and
#: 1.4 deg for the heading estimate's error. From kick_range (1.5 m) 6 deg puts the ball 0.16 m off the goal centre,
#: 0.2 m inside the post for the ball's centre (the mouth's half, 0.40 m, less the ball's radius): more than the
#: kick's own one-sigma scatter there (direction_spread 0.063 rad: 0.09 m), so a median kick stays in the goal.
GOAL_AIM = 6.0
GOALS = [
    Goal("kick_forward_travel_median", ">=", GOAL_TRAVEL, "the forward kick's median ball travel, m"),
    Goal("kick_forward_aim_error_median", "<=", GOAL_AIM, "the forward kick's median aim error at the goal, deg"),
]


@dataclasses.dataclass(frozen=True)
class Run:
    """One kick: which, shipped or baseline, from where (station.kick_trial.KickStart), with which percepts."""

    kick: str
    baseline: bool
    start: KickStart
    camera: bool


def runs(kicks: list[str], count: int, seed: int, camera: bool) -> list[Run]:
    """`count` starts per kick, each tried shipped and baseline (the same starts for both), from `seed`."""
    import numpy as np

    rng = np.random.default_rng(seed)  # one stream for all kicks: each kick gets starts of its own
    return [
        Run(kick, baseline, start, camera)
        for kick in kicks
        for start in kick_starts(rng, count, seed)
        for baseline in (False, True)
    ]


def kick(run: Run) -> dict[str, object]:
    """One KickTrial: the outcome as figures (travel m, direction error deg, set-up s, upright)."""
    params = dataclasses.replace(PlannerParams.load(), kick_action=run.kick)
    actions = {}
    if run.baseline:
        params = dataclasses.replace(params, kick_setup_time=0.0)
        old = BASELINE_DIR / f"{run.kick}.txt"
        if old.exists():
            actions[run.kick] = load_action(old)
    wall = time.perf_counter()
    start = run.start
    with KickTrial(
        start.robot, ball_offset=start.ball_offset, seed=start.seed, camera=run.camera, params=params, actions=actions
    ) as trial:
        outcome = trial.run()
    error = math.degrees(math.remainder(outcome.direction - math.radians(KICKS[run.kick]), math.tau))
    bx, by, heading = outcome.start  # where the ball lay, the robot's heading: when the kick itself began
    aim = math.atan2(-by, field.FIELD_LENGTH / 2 - bx)  # the goal centre, from the ball
    aim_error = math.degrees(math.remainder(heading + outcome.direction - aim, math.tau))
    moved = outcome.travel > 0.01
    return {
        "travel": outcome.travel,
        "error": abs(error) if moved else 180.0,
        "aim_error": abs(aim_error) if moved else 180.0,
        "setup": outcome.setup_time,
        "upright": outcome.upright,
        "wall": time.perf_counter() - wall,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="the forward kick only, 3 runs a row")
    p.add_argument("--runs", type=int, default=8, help="starts per kick")
    p.add_argument("--only", choices=list(KICKS), help="this kick alone")
    p.add_argument("--camera", action="store_true", help="percepts from the camera and vision (else the sensor model)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    kicks, count = (["kick_forward"], 3) if args.quick else ([args.only] if args.only else list(KICKS), args.runs)
    jobs = runs(kicks, count, args.seed, args.camera)
    wall = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        outcomes = pool.map(kick, jobs, chunksize=1)
    wall = time.perf_counter() - wall

    print(
        f"{'kick':>12} {'row':>8} {'robot (x, y, theta)':>22} {'travel m':>8} {'error deg':>9} {'set-up s':>8} "
        f"{'upright':>7} {'aim deg':>7}"
    )
    for job, o in zip(jobs, outcomes):
        x, y, theta = job.start.robot
        robot = f"({x:5.2f}, {y:5.2f}, {theta:5.2f})"
        print(
            f"{job.kick:>12} {'baseline' if job.baseline else 'shipped':>8} {robot:>22} {o['travel']:8.2f} "
            f"{o['error']:9.1f} {o['setup']:8.2f} {o['upright']!s:>7} {o['aim_error']:7.1f}"
        )

    figures: dict[str, dict[str, object]] = {
        "runs_per_row": {"value": count, "unit": "runs"},
        "percepts": {"value": "vision" if args.camera else "model", "unit": ""},
    }
    print()
    travels: dict[str, float] = {}  # m, median travel per row (kick, or kick_baseline)
    for name in kicks:
        for baseline in (False, True):
            rows = [o for j, o in zip(jobs, outcomes) if j.kick == name and j.baseline == baseline]
            prefix = f"{name}_baseline" if baseline else name
            travel = statistics.median(float(o["travel"]) for o in rows)
            error = statistics.median(float(o["error"]) for o in rows)
            setup = statistics.median(float(o["setup"]) for o in rows)
            falls = sum(not o["upright"] for o in rows)
            travels[prefix] = travel
            figures[f"{prefix}_travel_median"] = {"value": travel, "unit": "m"}
            figures[f"{prefix}_direction_error_median"] = {"value": error, "unit": "deg"}
            if name == "kick_forward":
                aim = statistics.median(float(o["aim_error"]) for o in rows)
                figures[f"{prefix}_aim_error_median"] = {"value": aim, "unit": "deg"}
                for figure, key in (("direction_error", "error"), ("aim_error", "aim_error")):  # median and range
                    figures |= spread(f"{prefix}_{figure}", [float(o[key]) for o in rows], "deg")
            figures[f"{prefix}_setup_time_median"] = {"value": setup, "unit": "s"}
            figures[f"{prefix}_falls"] = {"value": falls, "unit": "runs"}
            print(
                f"{prefix:>22}: travel {travel:5.2f} m, direction error {error:5.1f} deg, set-up {setup:4.2f} s, "
                f"{falls} of {len(rows)} fell" + (f", aim error {aim:5.1f} deg" if name == "kick_forward" else "")
            )
        travel_ratio = ratio(travels[name], travels[f"{name}_baseline"])
        figures[f"{name}_travel_ratio_vs_baseline"] = {"value": travel_ratio, "unit": "x"}
    print(f"wall time {wall:.0f} s with {args.workers} workers")
    figures |= spread("trial_wall_time", [float(o["wall"]) for o in outcomes], "s")  # type: ignore[arg-type]
    goals = GOALS if "kick_forward" in kicks else []  # --only another kick: nothing to judge
    return finish("kicks", figures, goals, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
