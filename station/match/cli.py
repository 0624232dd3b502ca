"""`cerberus match`: two teams play a whole match in one shared world (station/match/runner.py)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from station.match.rules import HALF, READY_TIME
from station.match.run_command import run_command
from station.match.runner import TEAM_KINDS, Match, MatchConfig
from station.recording import DEFAULT_DIRECTORY


def add_commands(commands: Any) -> None:
    """Add `match` to cerberus's sub-commands (an argparse subparsers object)."""
    p = commands.add_parser("match", help="two teams of player daemons play a match in one simulated world")
    for colour, default in (("red", "cerberus"), ("blue", "baseline")):
        p.add_argument(
            f"--{colour}",
            default=default,
            choices=tuple(TEAM_KINDS),
            help=f"how the {colour} team plays (default {default})",
        )
    p.add_argument("--players", type=int, default=4, help="robots a team, the goalie included (1..4, default 4)")
    p.add_argument("--half", type=float, default=HALF, help=f"s of game time a half (default {HALF:g})")
    p.add_argument("--seed", type=int, default=0, help="the match's seed (the world's and each player's)")
    p.add_argument(
        "--percepts",
        default="camera",
        choices=("camera", "model"),
        help="camera: vision on every robot's image; model: the sensor model's percepts (cheap)",
    )
    p.add_argument("--realtime", action="store_true", help="pace the world to the wall clock (else lockstep)")
    p.add_argument("--record", type=Path, metavar="DIR", help="record the world, the officials and every player")
    p.add_argument(
        "--record-into",
        type=Path,
        metavar="DIR",
        default=DEFAULT_DIRECTORY,
        help=f"where a recording started from the station goes: a new DIR/match-TIME (default {DEFAULT_DIRECTORY})",
    )
    p.add_argument("--summary", type=Path, metavar="FILE.json", help="write the match summary here")
    p.add_argument("--station-port", type=int, metavar="N", help="a station on this web port")
    p.add_argument(
        "--red-team",
        type=int,
        default=None,
        help="the red team's GameController number (default: a free pair for both teams)",
    )
    p.add_argument("--blue-team", type=int, default=None, help="the blue team's GameController number")
    p.add_argument(
        "--ready-time", type=float, default=READY_TIME, help=f"s of READY at the longest (default {READY_TIME:g})"
    )
    p.add_argument("--verbose", action="store_true", help="pass on every child process's output")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    try:
        config = MatchConfig(
            red=args.red,
            blue=args.blue,
            players=args.players,
            half=args.half,
            seed=args.seed,
            percepts=args.percepts,
            realtime=args.realtime,
            record=args.record,
            record_into=args.record_into,
            summary=args.summary,
            station_port=args.station_port,
            ready_time=args.ready_time,
            red_team=args.red_team,
            blue_team=args.blue_team,
            quiet=not args.verbose,
        )
    except ValueError as exc:
        print(f"cerberus match: {exc}", file=sys.stderr)
        return 2
    return run_command("match", lambda: Match(config).run().line())
