"""`cerberus kick-model`: measure each kick in the simulator and write its model beside its action file.

    cerberus kick-model [--kick NAME ...] [--runs 6] [--camera] [--workers 2] [--seed 0] [--dry-run]

Each run is a KickTrial (station/kick_trial.py) from one of its kick_starts: the robot somewhere in our half,
roughly facing the far goal, the ball at its chest (up to BALL_JITTER off the middle), a second of dribbling, then
the planner's kick action with that kick; the truth judges where the ball stopped. The model
(player/planner/kick_model.py) takes the circular mean of the directions, the median travel and both standard
deviations, and goes to NAME.kick.toml beside the action file (`--dry-run`: printed only). A kick in which the robot
fell or the ball hardly moved still counts: the planner must know how often a kick fails. A run in which no kick was
played (the set-up gave up: TIMEOUT or HOLD_LIMIT, KickOutcome.played False) is left out, and counted: the ball then
moved only by the set-up's walk, which says nothing of the kick (the set-up's failures are the kick action's to
mend, tests/bench/kicks.py shows them). A kick played in no run is not written (exit 1).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import multiprocessing
import statistics
from typing import Any

import numpy as np

from player.planner.kick_model import KickModel, write_kick_model
from player.planner.params import PlannerParams
from station.kick_trial import KickOutcome, KickStart, KickTrial, kick_starts

KICKS = ("kick_forward", "head_kick", "kick_left", "kick_right")


@dataclasses.dataclass(frozen=True)
class KickRun:
    """One measured kick: which, from where, and with the camera's percepts or the sensor model's."""

    kick: str
    start: KickStart
    camera: bool


def kick_runs(kick: str, count: int, seed: int, camera: bool) -> list[KickRun]:
    """`count` starts in our half for `kick`, drawn from `seed`."""
    return [KickRun(kick, start, camera) for start in kick_starts(np.random.default_rng(seed), count, seed)]


def measure(run: KickRun) -> KickOutcome:
    """One KickTrial with the planner's kick action set to `run.kick`."""
    params = dataclasses.replace(PlannerParams.load(), kick_action=run.kick)
    start = run.start
    with KickTrial(
        start.robot, ball_offset=start.ball_offset, seed=start.seed, camera=run.camera, params=params
    ) as trial:
        return trial.run()


def fit(outcomes: list[KickOutcome]) -> KickModel:
    """The model of a kick from the outcomes in which it was played (`played`; its `runs` counts them): circular
    mean direction, median travel, standard deviations. ValueError if it was played in none."""
    all_runs = len(outcomes)
    outcomes = [o for o in outcomes if o.played]
    if not outcomes:
        raise ValueError(f"no kick played in {all_runs} runs (every set-up gave up): nothing to fit")
    directions = [o.direction for o in outcomes]
    mean = math.atan2(sum(map(math.sin, directions)), sum(map(math.cos, directions)))
    deviations = [math.remainder(d - mean, math.tau) for d in directions]
    travels = [o.travel for o in outcomes]
    several = len(outcomes) > 1
    return KickModel(
        direction=mean,
        travel=statistics.median(travels),
        direction_spread=statistics.pstdev(deviations) if several else 0.0,
        travel_spread=statistics.pstdev(travels) if several else 0.0,
        runs=len(outcomes),
    )


def add_commands(commands: Any) -> None:
    """Add `kick-model` to cerberus's sub-commands (an argparse subparsers object)."""
    p = commands.add_parser("kick-model", help="measure kicks in the simulator and write their kick models")
    p.add_argument("--kick", action="append", choices=KICKS, help="a kick to measure (repeatable; default: all)")
    p.add_argument("--runs", type=int, default=6, help="kicks measured per kick (default 6)")
    p.add_argument("--camera", action="store_true", help="percepts from the camera and vision (else the sensor model)")
    p.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--dry-run", action="store_true", help="print the models, write nothing")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.runs < 1:
        print(f"cerberus kick-model: --runs {args.runs}: at least 1")
        return 2
    kicks = args.kick or list(KICKS)
    jobs = [job for kick in kicks for job in kick_runs(kick, args.runs, args.seed, args.camera)]
    with multiprocessing.get_context("spawn").Pool(max(1, args.workers)) as pool:
        outcomes = pool.map(measure, jobs, chunksize=1)
    percepts = "camera and vision" if args.camera else "the sensor model"
    status = 0
    for job, o in zip(jobs, outcomes):
        x, y, theta = job.start.robot
        print(
            f"{job.kick} from ({x:5.2f}, {y:5.2f}, {theta:5.2f}) seed {job.start.seed}: travel {o.travel:4.2f} m,"
            f" direction {math.degrees(o.direction):6.1f} deg, set-up {o.setup_time:4.2f} s, {o.cause or '-'}"
            + ("" if o.played else ", no kick played: left out")
        )
    for kick in kicks:
        mine = [o for j, o in zip(jobs, outcomes) if j.kick == kick]
        unplayed = [o.cause or "still setting up" for o in mine if not o.played]
        left_out = f"{len(unplayed)} of {len(mine)} runs left out, no kick played ({', '.join(unplayed) or 'none'})"
        try:
            model = fit(mine)
        except ValueError as error:
            print(f"{kick}: {error}; {left_out}: not written")
            status = 1
            continue
        falls = sum(not o.upright for o in mine if o.played)
        note = (
            f"Measured by `cerberus kick-model` on {model.runs} kicks (seed {args.seed}, percepts: {percepts};"
            f" {len(unplayed)} of {len(mine)} runs left out: no kick played)."
        )
        spread = math.degrees(model.direction_spread)
        print(
            f"{kick}: direction {math.degrees(model.direction):6.1f} deg +- {spread:4.1f},"
            f" travel {model.travel:4.2f} m +- {model.travel_spread:4.2f} ({falls} of {model.runs} fell); {left_out}"
        )
        if not args.dry_run:
            print(f"  written to {write_kick_model(kick, model, note)}")
    return status
