"""cerberus: one command for the common jobs. Sub-commands:

cerberus demo [--station-port 8080] [--seed N]    a simulated player and a station connected to it
cerberus colour-table train [--frames N] [--samples 20000] [--out FILE]    train a colour table in the simulator
cerberus log info FILE    a recorded log's channels, message counts, duration and size
cerberus train [INIT] [--out DIR] [--backend pool|serial|ray|robot]    train the walk (report Sec. 6.5)
cerberus fis FILE.fis X1 X2 ...    evaluate a fuzzy inference system once: name=value per output
cerberus match [--red cerberus|baseline|fixed] [--blue ...] [--players 4] [--half 600] [--seed N]    a whole match
cerberus kick-model [--kick NAME] [--runs 6]    measure kicks in the simulator, write their kick models
cerberus challenge passing|new-goal [--seed N] [--summary FILE]    a technical challenge with real players
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

#: Sub-command -> the module whose add_commands(subparsers) registers it. Only the module of the
#: sub-command given is imported, so `cerberus fis` does not load the simulator, viser or the station.
SUBCOMMANDS: dict[str, str] = {
    "demo": "station.demo",
    "colour-table": "station.calibration.cli",
    "log": "station.log_cli",
    "train": "station.training.cli",
    "fis": "player.planner.fis.command",
    "match": "station.match.cli",
    "kick-model": "station.kick_model_tool",
    "challenge": "station.match.challenge_cli",
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command line of cerberus: every sub-command, or just `only` (a key of SUBCOMMANDS)."""
    parser = argparse.ArgumentParser(prog="cerberus", description="Cerberus robot-soccer software.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module in SUBCOMMANDS.items():
        if only is None or name == only:
            importlib.import_module(module).add_commands(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Parse the command line and run the sub-command."""
    argv = sys.argv[1:] if argv is None else argv
    only = argv[0] if argv and argv[0] in SUBCOMMANDS else None  # else: all of them, for help and errors
    args = build_parser(only).parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(message)s")
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
