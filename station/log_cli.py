"""`cerberus log ...`: look at a recorded log from the command line.

cerberus log info FILE [--quick]    channels, message counts, duration, size, damage
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from protocol.log_format import LogError
from protocol.log_reader import LogReader


def info(args: argparse.Namespace) -> int:
    """Print a log's channels, message counts, duration and size; exit 1 if it is damaged, 2 if not a log."""
    try:
        reader = LogReader(args.file)
    except LogError as exc:
        print(f"cerberus log info: {exc}", file=sys.stderr)
        return 2
    with reader:
        damaged = 0 if args.quick else reader.verify()
        state = "complete" if reader.complete else "not closed by its writer (killed?): read up to its last chunk"
        print(f"{reader.path}: {reader.size / 1e6:.1f} MB, {state}")
        span = f"log time {reader.start:.2f}..{reader.end:.2f} s"
        line = f"duration {reader.duration:.2f} s ({span}), {len(reader)} messages"
        if reader.frame_type is not None and len(reader.frames):
            first = reader.frame_number(int(reader.frames[0]))
            last = reader.frame_number(int(reader.frames[-1]))
            line += f", {len(reader.frames)} camera frames ({first}..{last})"
        print(line)
        rows = [("channel", "messages", "rate (Hz)", "first (s)", "last (s)")]
        for channel in reader.channels():
            span = channel.end - channel.start
            rate = f"{(channel.count - 1) / span:.1f}" if span > 0 else "-"
            rows.append((channel.type, str(channel.count), rate, f"{channel.start:.2f}", f"{channel.end:.2f}"))
        widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
        for name, *cells in rows:
            print("  " + name.ljust(widths[0]) + "".join("  " + cell.rjust(w) for cell, w in zip(cells, widths[1:])))
        for warning in reader.warnings:
            print(f"warning: {warning}")
        if args.quick:
            print("(chunks not checked: --quick)")
        return 1 if damaged or any("damaged" in w for w in reader.warnings) else 0


def add_commands(commands: Any) -> None:
    """Add `log info` to cerberus's sub-commands (an argparse subparsers object)."""
    p = commands.add_parser("log", help="look at a recorded log (MCAP)")
    sub = p.add_subparsers(dest="log_command", required=True, metavar="COMMAND")
    q = sub.add_parser("info", help="channels, message counts, duration and size of a log")
    q.add_argument("file", metavar="FILE", help="the .mcap log")
    q.add_argument("--quick", action="store_true", help="do not decompress the chunks to check them")
    q.set_defaults(run=info)
