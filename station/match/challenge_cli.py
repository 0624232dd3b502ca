"""`cerberus challenge passing|new-goal [--seed N] [--summary FILE]`: the report's technical challenges (issue 17)
in the shared world with real players (station/match/challenge.py)."""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from typing import Any

from player.planner.challenge_band import home
from station.match.challenge import Challenge, ChallengeConfig, Setup
from station.match.passing_referee import PassingReferee

PASSING_TIME = 120.0  # s: the passing challenge's 2 minutes
BALL_AHEAD = 0.25  # m: the ball starts this far in front of player 1


def passing_setup() -> Setup:
    """Three red robots at their homes either side of the band, facing across it; the ball before player 1."""
    robots = []
    for number in (1, 2, 3):
        x, y = home(number)
        robots.append(("red", number, x, y, 0.0 if x < 0 else math.pi))
    x1, y1 = home(1)
    return Setup(
        robots=tuple(robots),
        ball=(x1 + BALL_AHEAD, y1),
        players=(1, 2, 3),
        player_options=("--planner", "passing"),
        world_options=(),
        duration=PASSING_TIME,
        referee=PassingReferee,
    )


SETUPS = {"passing": passing_setup}


def add_commands(commands: Any) -> None:
    """Add `challenge` to cerberus's sub-commands (an argparse subparsers object)."""
    p = commands.add_parser("challenge", help="a technical challenge (passing, new-goal) with real players")
    p.add_argument("kind", choices=tuple(SETUPS), help="which challenge")
    p.add_argument("--seed", type=int, default=0, help="the world's and the players' seed")
    p.add_argument("--time", type=float, default=None, help="s of simulated time (default: the challenge's own)")
    p.add_argument("--percepts", default="camera", choices=("camera", "model"), help="camera (default) or model")
    p.add_argument("--summary", type=argparse.FileType("w"), default=None, metavar="FILE", help="JSON summary")
    p.add_argument("--verbose", action="store_true", help="pass on every child process's output")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    logging.getLogger("station.match").setLevel(logging.INFO)
    summary = args.summary
    config = ChallengeConfig(args.kind, args.seed, args.time, args.percepts, None, quiet=not args.verbose)
    try:
        result = Challenge(config, SETUPS[args.kind]()).run()
    except KeyboardInterrupt:
        print("cerberus challenge: stopped (every process it started is stopped)", file=sys.stderr)
        return 130
    except RuntimeError as exc:
        print(f"cerberus challenge: {exc}", file=sys.stderr)
        return 1
    if summary is not None:
        from dataclasses import asdict

        json.dump(asdict(result), summary, indent=2, default=str)
        summary.close()
    print(f"challenge {args.kind}: {result.referee.get('line')} in {result.duration:.0f} s", flush=True)
    return 0
