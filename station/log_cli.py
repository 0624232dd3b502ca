"""`cerberus log ...`: look at a recorded log from the command line.

cerberus log info FILE [--quick]    channels, message counts, duration, size, damage
cerberus log export --foxglove IN OUT   IN rewritten with Foxglove's schemas (station/foxglove/export.py)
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


def export(args: argparse.Namespace) -> int:
    """Export a log for Foxglove; exit 1 if the log is damaged or messages were skipped (what could be read is
    exported), 2 if it is not a log or OUT cannot be written."""
    from station.foxglove.export import export_foxglove  # the SDK is loaded only for this command

    source, target = args.foxglove
    try:
        report = export_foxglove(source, target)
    except LogError as exc:
        print(f"cerberus log export: {exc}", file=sys.stderr)
        return 2
    speed = f"{report.speed:.1f}x real time" if report.speed is not None else "an empty log"
    print(
        f"{report.target}: {report.written} Foxglove messages on {len(report.topics)} topics from {report.read} "
        f"messages ({report.duration:.2f} s of log) in {report.wall:.2f} s ({speed})"
    )
    for warning in report.warnings:
        print(f"warning: {warning}")
    for kind, count in sorted(report.skipped.items()):
        print(f"skipped: {count} {kind} messages that could not be converted")
    return 1 if report.warnings or report.skipped else 0


def add_commands(commands: Any) -> None:
    """Add `log info` and `log export` to cerberus's sub-commands (an argparse subparsers object)."""
    p = commands.add_parser("log", help="look at a recorded log (MCAP)")
    sub = p.add_subparsers(dest="log_command", required=True, metavar="COMMAND")
    q = sub.add_parser("info", help="channels, message counts, duration and size of a log")
    q.add_argument("file", metavar="FILE", help="the .mcap log")
    q.add_argument("--quick", action="store_true", help="do not decompress the chunks to check them")
    q.set_defaults(run=info)
    q = sub.add_parser("export", help="rewrite a log for another viewer (Foxglove)")
    q.add_argument(
        "--foxglove",
        nargs=2,
        metavar=("IN", "OUT"),
        required=True,
        help="write OUT (a new .mcap) with Foxglove's well-known schemas from the log IN",
    )
    q.set_defaults(run=export)
