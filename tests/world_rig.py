"""Test and bench helpers: a world server (sim/server.py) on its own thread, raw body links and station links to
it, and our daemons as child processes."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from typing import TypeVar

import numpy as np

from protocol.body_link import MAX_FRAME, BodyFrame, BodyTargets, Claimed, claim_robot
from protocol.framing import Connection
from protocol.messages import JointTargets, Subscribe
from protocol.posture import stand_pose
from protocol.schema import Message
from sim.arena import Arena, ArenaConfig
from sim.server import WorldOptions, WorldServer
from station.player_process import stop_process

M = TypeVar("M", bound=Message)

#: Four motion frames of the stand pose: a camera frame's worth of targets.
STAND = JointTargets(np.tile(stand_pose().astype(np.float32), (4, 1)))


class RunningWorld:
    """`with RunningWorld(config, options) as world:` serves an Arena until the block ends (`world.server`)."""

    def __init__(self, config: ArenaConfig | None = None, options: WorldOptions | None = None) -> None:
        config = config if config is not None else ArenaConfig(red=2, blue=1, camera=False)
        options = options if options is not None else WorldOptions(percepts="model" if not config.camera else "camera")
        self.arena = Arena(config)
        self.server = WorldServer(self.arena, options)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.server.run, args=(self.stop.is_set,), name="world", daemon=True)

    def __enter__(self) -> RunningWorld:
        self.server.start()
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop.set()
        self.server.stop()  # first: closing the links ends a lockstep wait for their answers (up to step_timeout)
        self.thread.join(30)
        self.arena.close()

    @property
    def alive(self) -> bool:
        """The world's thread runs (nothing a player sent ended it)."""
        return self.thread.is_alive()

    def link(self, team: int = 1, number: int = 1, token: str | None = None) -> tuple[Connection, Claimed]:
        """A raw body link, robot claimed (ClaimRefused if the world refuses it)."""
        conn = Connection.connect("127.0.0.1", self.server.port, max_frame=MAX_FRAME)
        try:
            return conn, claim_robot(conn, team, number, token, "pytest")
        except BaseException:
            conn.close()
            raise

    def station(self, streams: dict[str, float], token: str | None = None) -> Connection:
        """A station on this world's station link, subscribed to `streams` (name -> Hz)."""
        return station_link(self.server.station_port, streams, token)


def station_link(port: int, streams: dict[str, float], token: str | None = None) -> Connection:
    """A station on the station link of the world on `port` (loopback), subscribed to `streams` (name -> Hz)."""
    conn = Connection.connect("127.0.0.1", port)
    conn.client_handshake("station", "pytest", token)
    conn.send(Subscribe(streams))
    return conn


def latest(conn: Connection, kind: type[M], within: float) -> M | None:
    """The last message of `kind` received on `conn` within `within` s, or None if none came."""
    found, deadline = None, time.monotonic() + within
    while (remaining := deadline - time.monotonic()) > 0:
        try:
            msg = conn.receive(remaining).message
        except TimeoutError:
            break
        if isinstance(msg, kind):
            found = msg
    return found


def next_frame(conn: Connection, timeout: float = 10.0) -> BodyFrame:
    """The next BodyFrame on a raw link (AssertionError on anything else)."""
    msg = conn.receive(timeout).message
    assert isinstance(msg, BodyFrame), f"expected a body_frame, got {msg!r}"
    return msg


def answer(conn: Connection, frame: BodyFrame, targets: JointTargets = STAND) -> None:
    """Answer `frame` on a raw link."""
    conn.send(BodyTargets(frame.sensor.frame, targets))


class Daemon:
    """A daemon of ours (`python -m sim ...`, `python -m player ...`) as a child process whose stdout lines are
    kept (`lines`), so a test can wait for the one saying where it listens or what it claimed."""

    def __init__(self, *argv: str) -> None:
        self.argv = [sys.executable, *argv]
        self.lines: list[str] = []
        self._new_line = threading.Condition()
        self.process = subprocess.Popen(
            self.argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        threading.Thread(target=self._read, name=f"stdout-{argv[1]}", daemon=True).start()

    def _read(self) -> None:
        assert self.process.stdout is not None
        for line in self.process.stdout:  # drained to the end: a child blocked on a full pipe would stall
            with self._new_line:
                self.lines.append(line.rstrip("\n"))
                self._new_line.notify_all()
        with self._new_line:
            self._new_line.notify_all()

    def wait_line(self, pattern: str, timeout: float = 60.0, start: int = 0) -> re.Match[str]:
        """The first line from index `start` on matching `pattern` (re.search); AssertionError after `timeout` s."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        with self._new_line:
            while True:
                for line in self.lines[start:]:
                    found = regex.search(line)
                    if found:
                        return found
                remaining = deadline - time.monotonic()
                if remaining <= 0 or (self.process.poll() is not None and not self._new_line.wait(0.2)):
                    raise AssertionError(
                        f"{' '.join(self.argv)}: no line matching {pattern!r} within {timeout:g} s "
                        f"(exit code {self.process.poll()}); it said: {self.lines[-5:]}"
                    )
                self._new_line.wait(min(remaining, 0.2))

    def kill(self) -> None:
        """SIGKILL: no goodbye, as a crash."""
        self.process.kill()
        self.process.wait(10)

    def stop(self, timeout: float = 20.0) -> int:
        """SIGTERM, then SIGKILL after `timeout` s; the exit code."""
        return stop_process(self.process, timeout)
