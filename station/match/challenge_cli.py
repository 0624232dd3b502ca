"""`cerberus challenge passing|new-goal [--seed N] [--summary FILE]`: the report's technical challenges (issue 17)
in the shared world with real players (station/match/challenge.py)."""

from __future__ import annotations

import argparse
import math
import random
from pathlib import Path
from typing import Any

from player.planner.challenge_band import home
from protocol import field
from station.match.challenge import Challenge, ChallengeConfig, Setup
from station.match.new_goal_referee import NewGoalReferee
from station.match.passing_referee import PassingReferee
from station.match.run_command import run_command

PASSING_TIME = 120.0  # s: the passing challenge's 2 minutes
BALL_AHEAD = 0.45  # m: the ball starts this far in front of player 1 (in its camera's view)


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


NEW_GOAL_TIME = 180.0  # s: the new-goal challenge's 3 minutes
NEW_GOAL = field.SKYBLUE  # the goal red attacks (red defends the yellow one) is the new goal
ATTACKER = 2  # red 2: the multi-layer planner's attacker by number
NEW_GOAL_START = (0.3, 0.0, 0.0)  # m, m, rad: the attacker's start, world frame
#: m, m, rad: red 1, without a player, stands out of play on the carpet's border (an arena's red robots are 1..n,
#: and the attacker must be number 2 to play the attacker's role)
PARKED = (-2.5, -1.9, math.pi / 2)
NEW_GOAL_BALL = (0.8, 0.3)  # m: the ball's start, and where it is put back after a goal or an out
#: m, world frame: where the static robots stand (in the attacked half, about the goal); their headings are drawn
STATIC_ROBOTS = ((1.7, 0.45), (1.5, -0.55), (2.25, -0.35))


def new_goal_setup(seed: int) -> Setup:
    """The attacker in the middle, the ball ahead, three static blue robots at headings drawn from `seed`."""
    rng = random.Random(seed)
    robots = [("red", 1, *PARKED), ("red", ATTACKER, *NEW_GOAL_START)]
    for number, (x, y) in enumerate(STATIC_ROBOTS, start=1):
        robots.append(("blue", number, x, y, rng.uniform(-math.pi, math.pi)))
    goal_x = field.GOAL_CENTRES[NEW_GOAL][0]
    return Setup(
        robots=tuple(robots),
        ball=NEW_GOAL_BALL,
        players=(ATTACKER,),
        player_options=("--planner", "new-goal"),
        world_options=("--new-goal", NEW_GOAL),
        duration=NEW_GOAL_TIME,
        referee=lambda: NewGoalReferee(("red", ATTACKER), NEW_GOAL_BALL, goal_x),
    )


SETUPS = {"passing": lambda seed: passing_setup(), "new-goal": new_goal_setup}


def add_commands(commands: Any) -> None:
    """Add `challenge` to cerberus's sub-commands (an argparse subparsers object)."""
    p = commands.add_parser("challenge", help="a technical challenge (passing, new-goal) with real players")
    p.add_argument("kind", choices=tuple(SETUPS), help="which challenge")
    p.add_argument("--seed", type=int, default=0, help="the world's and the players' seed")
    p.add_argument("--time", type=float, default=None, help="s of simulated time (default: the challenge's own)")
    p.add_argument("--percepts", default="camera", choices=("camera", "model"), help="camera (default) or model")
    p.add_argument("--summary", type=Path, default=None, metavar="FILE", help="write the JSON summary here")
    p.add_argument("--verbose", action="store_true", help="pass on every child process's output")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    config = ChallengeConfig(args.kind, args.seed, args.time, args.percepts, args.summary, quiet=not args.verbose)

    def play() -> str:
        result = Challenge(config, SETUPS[args.kind](args.seed)).run()
        return f"challenge {args.kind}: {result.referee.get('line')} in {result.duration:.0f} s"

    return run_command("challenge", play)
