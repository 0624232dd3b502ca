"""cerberus-station: the web station for one player.

cerberus-station --player 127.0.0.1:54000 [--token T] [--host 127.0.0.1] [--port 8080] [--log-dir logs]
cerberus-station --replay logs/2026-12-12T10-00-00.mcap     (no player: straight into the replay)
cerberus-station --world 127.0.0.1:54001 [--match 127.0.0.1:54100]   (a whole match: station/match_station.py)
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable

from protocol.log_format import LogError
from station.address import parse_address
from station.app import LOOPBACK, StationApp
from station.match_station import MatchStationApp
from station.recording import DEFAULT_DIRECTORY
from station.signals import StopSignals


def build_parser() -> argparse.ArgumentParser:
    """The command line of cerberus-station."""
    parser = argparse.ArgumentParser(prog="cerberus-station", description="Web station for a Cerberus player.")
    parser.add_argument("--player", metavar="HOST:PORT", help="the player's dock, e.g. 127.0.0.1:54000")
    parser.add_argument("--replay", metavar="FILE", help="open a recorded log at once (without --player: no player)")
    parser.add_argument(
        "--world", metavar="HOST:PORT", help="a shared world's station link (cerberus-sim): every robot on the field"
    )
    parser.add_argument(
        "--match",
        metavar="HOST:PORT",
        help="with --world: the match officials' feed (cerberus match): the game, the team, each player's dock",
    )
    parser.add_argument(
        "--replay-match", metavar="DIR", help="replay a match recording (cerberus match --record DIR) as one timeline"
    )
    parser.add_argument("--log-dir", default=str(DEFAULT_DIRECTORY), help="where recordings go (default ./logs)")
    parser.add_argument("--token", default=None, help="shared token the player asks for (needed beyond loopback)")
    parser.add_argument(
        "--host",
        default=LOOPBACK,
        help="address the web page listens on (default 127.0.0.1; the page has no authentication)",
    )
    parser.add_argument("--port", type=int, default=8080, help="web port (default 8080; the next free one if busy)")
    parser.add_argument("--verbose", action="store_true", help="log the link's reconnects")
    return parser


def warn_if_exposed(host: str) -> None:
    """Say so when the page is served beyond this machine (viser has no authentication)."""
    if host not in (LOOPBACK, "localhost", "::1"):
        print(f"warning: serving the station on {host}: anyone who can reach it can drive the robot", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run the station until Ctrl-C or SIGTERM."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.world is not None or args.replay_match is not None:
        return run_match_station(parser, args)
    if args.match is not None:
        parser.error("--match goes with --world HOST:PORT")
    if args.player is None and args.replay is None:
        parser.error("give --player HOST:PORT, --world HOST:PORT, or --replay FILE")
    player_host, player_port = None, 0
    if args.player is not None:
        try:
            player_host, player_port = parse_address(args.player)
        except ValueError as exc:
            parser.error(f"--player: {exc}")
    set_up_logging(args)

    def page() -> StationApp:
        return StationApp(
            player_host,
            player_port,
            token=args.token,
            host=args.host,
            port=args.port,
            replay=args.replay,
            log_directory=args.log_dir,
        )

    source = f"player {player_host}:{player_port}" if player_host is not None else f"replay {args.replay}"
    return serve(page, "--replay", source)


def run_match_station(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    """`--world` (and `--match`): the station of a whole match, until Ctrl-C or SIGTERM."""
    if args.player is not None or args.replay is not None:
        parser.error("--world and --replay-match show a match: --player and --replay go without them")
    if args.world is not None and args.replay_match is not None:
        parser.error("--world (live) or --replay-match DIR (recorded), not both")
    addresses = {}
    for option in ("world", "match"):
        value = getattr(args, option)
        if value is not None:
            try:
                addresses[option] = parse_address(value)
            except ValueError as exc:
                parser.error(f"--{option}: {exc}")
    set_up_logging(args)

    def page() -> MatchStationApp:
        return MatchStationApp(
            addresses.get("world"),
            addresses.get("match"),
            token=args.token,
            host=args.host,
            port=args.port,
            log_directory=args.log_dir,
            replay=args.replay_match,
        )

    source = f"world {args.world}, officials {args.match or 'none'}"
    return serve(page, "--replay-match", source if args.world is not None else f"match recording {args.replay_match}")


def serve(page: Callable[[], StationApp | MatchStationApp], option: str, source: str) -> int:
    """Build the page, say where it is, serve it until Ctrl-C or SIGTERM, then stop it; the exit code (2: the
    log `option` names cannot be read)."""
    with StopSignals() as signals:
        try:
            app = page().start()
        except LogError as exc:
            print(f"cerberus-station: {option}: {exc}", file=sys.stderr)
            return 2
        try:
            print(f"station: {app.url}  ({source}; Ctrl-C stops)", flush=True)
            while not signals.wait(0.5):
                pass
        finally:
            app.stop()
    print("station: stopped", flush=True)
    return 0


def set_up_logging(args: argparse.Namespace) -> None:
    """The log level the options ask for, and a warning when the page is served beyond this machine."""
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(message)s")
    warn_if_exposed(args.host)


if __name__ == "__main__":
    sys.exit(main())
