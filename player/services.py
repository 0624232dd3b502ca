"""The services beside the Core, from the command line: log recorder, crash log, console and Foxglove server.

`cerberus-player` adds their options with `add_options`, builds `Services` before the
Dock (so their commands are in the dock's Welcome), starts them with the dock and
puts them between the Core and the Dock with `attach` (player.outlets.Outlets).
"""

from __future__ import annotations

import argparse
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from player.console import Console
from player.core import Core
from player.crashlog import CrashLogWriter
from player.dock import Dock
from player.outlets import Outlets
from player.recorder import LogRecorder
from protocol.messages import PLAYER_STREAMS
from protocol.tcp_server import is_loopback

if TYPE_CHECKING:
    from player.foxglove.live_server import FoxgloveServer
    from protocol.foxglove_conversion import Conversion

log = logging.getLogger("player.services")

CRASH_SUFFIX = ".crash.txt"  # a recording's crash log: the log's name with this instead of .mcap


def add_options(p: argparse.ArgumentParser) -> None:
    """--record, --record-streams, --crash-log, --console-port, --console-host."""
    g = p.add_argument_group("recording, crash log and console")
    g.add_argument("--record", metavar="DIR", default=None, help="record the streams to a new MCAP log in DIR")
    g.add_argument(
        "--record-streams",
        metavar="A,B,...",
        default=None,
        help=f"which streams to record (default all: {','.join(PLAYER_STREAMS)})",
    )
    g.add_argument(
        "--crash-log",
        metavar="FILE",
        default=None,
        help=f"append crash reports and uncaught exceptions to FILE (default with --record: beside the log, "
        f"NAME{CRASH_SUFFIX}; else none)",
    )
    g.add_argument(
        "--console-port", type=int, default=0, help="console TCP port (telnet/nc; default 0: a free port; -1: none)"
    )
    g.add_argument("--console-host", default="127.0.0.1", help="console address (beyond loopback needs --token)")
    g.add_argument(
        "--foxglove-port",
        type=int,
        default=-1,
        metavar="N",
        help="serve the streams live to Foxglove over its WebSocket protocol on port N (0: a free port; "
        "default -1: none)",
    )
    g.add_argument(
        "--foxglove-host",
        default="127.0.0.1",
        help="the Foxglove server's address: loopback only (its protocol cannot carry the token)",
    )


def check_options(args: argparse.Namespace, p: argparse.ArgumentParser) -> None:
    """Reject unknown stream names and impossible ports, naming them (p.error exits)."""
    if args.record_streams is not None:
        names = [s.strip() for s in args.record_streams.split(",") if s.strip()]
        unknown = sorted(set(names) - set(PLAYER_STREAMS))
        if unknown or not names:
            p.error(f"--record-streams: unknown stream(s) {', '.join(unknown) or '(none given)'}; "
                    f"streams: {', '.join(PLAYER_STREAMS)}")
        args.record_streams = names
        if args.record is None:
            p.error("--record-streams needs --record DIR")
    if not -1 <= args.console_port <= 65535:
        p.error(f"--console-port {args.console_port} is outside -1..65535")
    if not -1 <= args.foxglove_port <= 65535:
        p.error(f"--foxglove-port {args.foxglove_port} is outside -1..65535")
    if args.foxglove_port >= 0 and not is_loopback(args.foxglove_host):
        p.error(
            f"--foxglove-host {args.foxglove_host}: Foxglove's WebSocket protocol cannot carry the shared token "
            f"that listening beyond loopback requires; the Foxglove server listens on loopback only"
        )


class Services:
    """The recorder, crash log, console and Foxglove server one player runs, as its options ask."""

    def __init__(
        self, args: argparse.Namespace, core: Core, name: str, foxglove_conversions: Sequence[Conversion] = ()
    ) -> None:
        """Opens the log and the crash log and registers the services' commands (LogError, OSError if it cannot).
        `foxglove_conversions`: what the Foxglove server converts besides the player's own streams (the
        composition root's truth)."""
        self.core = core
        self.recorder: LogRecorder | None = None
        self.crash_log: CrashLogWriter | None = None
        self.console: Console | None = None
        self.foxglove: FoxgloveServer | None = None
        self._handlers: list[logging.Handler] = []
        self._closed = False
        if args.record is not None:
            streams = args.record_streams if args.record_streams is not None else None
            self.recorder = LogRecorder(args.record, streams, metadata={"player": name})
        crash_path = args.crash_log
        if crash_path is None and self.recorder is not None:
            crash_path = self.recorder.path.with_name(self.recorder.path.stem + CRASH_SUFFIX)
        if crash_path is not None:
            self.crash_log = CrashLogWriter(Path(crash_path), self._clock)
            self.crash_log.register(core.commands)
            self.crash_log.install_hooks()
        if args.console_port >= 0:
            self.console = Console(core.commands, host=args.console_host, port=args.console_port, token=args.token,
                                   name=name)
            self.console.register(core.commands)
        if args.foxglove_port >= 0:
            from player.foxglove.live_server import FoxgloveServer  # the SDK is loaded only when asked for

            self.foxglove = FoxgloveServer(
                args.foxglove_host, args.foxglove_port, name=name, conversions=foxglove_conversions
            )

    def _clock(self) -> tuple[float | None, int | None]:
        frame = self.core.frame
        return (frame.time, frame.frame) if frame is not None else (None, None)

    def _sim_time(self) -> float:
        frame = self.core.frame
        return frame.time if frame is not None else 0.0

    def start(self) -> None:
        """Start listening (the console, the Foxglove server); OSError if a port is taken."""
        if self.foxglove is not None:
            self.foxglove.start()
        if self.console is not None:
            self.console.start()
            handler = self.console.log_handler(self._sim_time)
            logging.getLogger().addHandler(handler)
            self._handlers.append(handler)

    def attach(self, dock: Dock) -> Outlets:
        """The Core's outlets: the dock, the recorder and crash log as sinks, the console as a command source."""
        outlets = Outlets(dock)
        if self.recorder is not None:
            outlets.add_sink(self.recorder)
        if self.crash_log is not None:
            outlets.add_sink(self.crash_log)
        if self.foxglove is not None:
            outlets.add_sink(self.foxglove)
        if self.console is not None:
            outlets.add_source(self.console)
        return outlets

    def announce(self, prefix: str) -> None:
        """Print where the console listens and where the logs go (one line each; supervisors read them)."""
        if self.console is not None:
            print(f"{prefix}: console on {self.console.host}:{self.console.port}", flush=True)
        if self.foxglove is not None:
            print(f"{prefix}: foxglove on {self.foxglove.url}", flush=True)
        if self.recorder is not None:
            print(f"{prefix}: recording to {self.recorder.path}", flush=True)
        if self.crash_log is not None:
            print(f"{prefix}: crash log {self.crash_log.path}", flush=True)

    def close(self) -> None:
        """Stop the console and finish the log (its footer); safe to call twice. The crash log's hooks stay:
        an exception that ends the daemon reaches them after this."""
        if self._closed:
            return
        self._closed = True
        for handler in self._handlers:
            logging.getLogger().removeHandler(handler)
        self._handlers.clear()
        if self.console is not None:
            self.console.stop()
        if self.foxglove is not None:
            f = self.foxglove
            f.stop()
            log.info(
                "Foxglove server: %d messages sent, %d dropped, %d failed, %d bad inputs from clients ignored",
                f.sent,
                f.dropped,
                f.failed,
                f.bad_input,
            )
        if self.recorder is not None:
            path = self.recorder.stop()
            r = self.recorder
            log.info("log %s: %d messages written, %d dropped%s", path, r.written, r.dropped,
                     f", stopped early: {r.error}" if r.error else "")
