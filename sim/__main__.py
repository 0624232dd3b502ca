"""`cerberus-sim`: one world (sim/arena.py) served to players over body links and to stations (sim/server.py).

Prints `cerberus-sim: world on HOST:PORT` once the body links listen (then `station link on HOST:PORT`),
runs until SIGINT or SIGTERM, and prints each robot's link figures (frames, answers, lateness) at exit.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path

from protocol.body_link import PERCEPTS_MODES
from protocol.daemon import start_daemon
from sim.arena import TEAM_SIZE, Arena, ArenaConfig
from sim.server import HOLD_MODES, STEP_TIMEOUT, WorldOptions, WorldServer

DEFAULT_PORT = 55000  # the body links; the station link takes the next port by default

log = logging.getLogger("sim")


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="cerberus-sim", description="Run one simulated world that players drive.")
    p.add_argument("--port", type=int, default=DEFAULT_PORT, help="body link port (0: any free port)")
    p.add_argument(
        "--station-port",
        type=int,
        default=None,
        help="station link port (WorldTruth, commands); default: --port + 1 (0: any free port)",
    )
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="where both links listen (beyond loopback needs --token and --station-token)",
    )
    p.add_argument("--token", default=None, help="shared token players must present on the body link")
    p.add_argument(
        "--station-token",
        default=None,
        help="shared token stations (the officials) must present on the station link; not --token",
    )
    p.add_argument("--seed", type=int, default=0, help="the world's seed (every robot's noise, the sensor model)")
    p.add_argument(
        "--realtime", action="store_true", help="pace the world to the wall clock; players that fall behind lose frames"
    )
    p.add_argument("--red", type=int, default=4, help=f"robots in red, 0..{TEAM_SIZE}")
    p.add_argument("--blue", type=int, default=4, help=f"robots in blue, 0..{TEAM_SIZE}")
    p.add_argument("--red-team", type=int, default=1, help="GameController team number of the red robots")
    p.add_argument("--blue-team", type=int, default=2, help="GameController team number of the blue robots")
    p.add_argument(
        "--placement",
        type=Path,
        default=None,
        metavar="FILE",
        help="start positions (TOML, see sim/arena.py); default: the rules' kick-off set-up",
    )
    p.add_argument(
        "--new-goal",
        default="",
        choices=("", "yellow", "skyblue"),
        metavar="COLOUR",
        help="build the goal of this colour as the new-goal challenge's frame (sim/world.py)",
    )
    p.add_argument(
        "--percepts",
        default="camera",
        choices=PERCEPTS_MODES,
        help="camera: each robot's image (the player's vision); model: the sensor model's percepts",
    )
    p.add_argument(
        "--step-timeout",
        type=float,
        default=STEP_TIMEOUT,
        help=f"s of wall time the world waits for a player's answer (default {STEP_TIMEOUT:g})",
    )
    p.add_argument(
        "--on-disconnect", default="stand", choices=HOLD_MODES, help="what a robot does when its player's link closes"
    )
    p.add_argument(
        "--render-workers",
        type=int,
        default=0,
        help="processes drawing the cameras besides the world's (sim/render_pool.py; default 0: none)",
    )
    p.add_argument(
        "--wait-players",
        type=int,
        default=None,
        help="claims the world waits for before its first frame (default: every robot placed; 0: start at once)",
    )
    p.add_argument(
        "--exact-lockstep",
        action="store_true",
        help="write the players' answers before the next frame (they start at the frame answered), not pipelined "
        "(the next frame made while they think, their targets starting a frame later)",
    )
    p.add_argument("--log-level", default="INFO", choices=("DEBUG", "INFO", "WARNING", "ERROR"))
    args = p.parse_args(argv)
    if args.station_port is None:
        args.station_port = args.port + 1 if args.port else 0
    for name in ("port", "station_port"):
        if not 0 <= getattr(args, name) <= 65535:
            p.error(f"--{name.replace('_', '-')} {getattr(args, name)} is outside 0..65535")
    if not 0 <= args.seed < 2**32:
        p.error(f"--seed {args.seed} is outside 0..2^32-1")
    robots = args.red + args.blue
    if args.wait_players is None:  # a match starts with everyone, the same way at the same seed
        args.wait_players = robots
    if not 0 <= args.wait_players <= robots:
        p.error(f"--wait-players {args.wait_players}: 0..{robots} (--red + --blue), or the world never starts")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    stop = start_daemon(args.log_level)
    try:
        camera = args.percepts == "camera"
        config = ArenaConfig(
            red=args.red,
            blue=args.blue,
            seed=args.seed,
            camera=camera,
            placement=args.placement,
            render_workers=args.render_workers if camera else 0,
            new_goal=args.new_goal,
        )
        options = WorldOptions(
            host=args.host,
            port=args.port,
            station_port=args.station_port,
            token=args.token,
            station_token=args.station_token,
            percepts=args.percepts,
            realtime=args.realtime,
            step_timeout=args.step_timeout,
            on_disconnect=args.on_disconnect,
            red_team=args.red_team,
            blue_team=args.blue_team,
            wait_players=args.wait_players,
            pipeline=not args.exact_lockstep,
        )
    except ValueError as exc:  # ArenaConfigError, a bad option: each names what
        print(f"cerberus-sim: {exc}", file=sys.stderr)
        return 2
    try:
        arena = Arena(config)  # a bad placement file: PlacementError names the file and the entry
    except (ValueError, OSError) as exc:
        print(f"cerberus-sim: {exc}", file=sys.stderr)
        return 2
    try:
        server = WorldServer(arena, options)
        server.start()
    except (OSError, ValueError) as exc:
        arena.close()
        print(f"cerberus-sim: {exc}", file=sys.stderr)
        return 2
    # Lines a supervisor (cerberus match, tests) can wait for: where the links listen.
    print(f"cerberus-sim: world on {args.host}:{server.port}", flush=True)
    print(f"cerberus-sim: station link on {args.host}:{server.station_port}", flush=True)
    robots = ", ".join(map(str, arena.robots)) or "no robots"
    log.info(
        "world of %s (red: team %d, blue: team %d), %s",
        robots,
        args.red_team,
        args.blue_team,
        "real time" if args.realtime else "lockstep",
    )
    try:
        server.run(stop.is_set)
    finally:
        server.stop()
        arena.close()
        for line in server.summary():
            print(f"cerberus-sim: {line}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
