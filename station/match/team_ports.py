"""Team numbers for a match whose team-message ports no other match on this machine uses (issues 15, 17).

Each team's messages are broadcast to the port 10000 + team (protocol/gamecontroller.py's TEAM_PORT_BASE). Two
matches on one machine with the same team numbers hear each other's players: in two model matches started together,
every red player took the other match's reds for mates (only its own number's namesake refused), their role claims
mixed (three times the role news), and each GameController counted both matches' messages, so both red teams went
over the budget and lost their goals. A port is free when a socket bound without SO_REUSEADDR can take it (where any
socket is bound, it cannot). Picking a port and holding it happen under a lock file, so two matches starting
together cannot both find the same port free before either has bound it: `TeamPorts` keeps each chosen port bound
(with SO_REUSEADDR, so the players and the match's team ear join it) until `close()`. A held socket reads nothing;
its receive buffer is kept small, and the kernel drops what does not fit.
"""

from __future__ import annotations

import fcntl
import socket
import tempfile
from pathlib import Path

from protocol.gamecontroller import NO_TEAM, TEAM_PORT_BASE
from station.match.gc_link import LOOPBACK_BROADCAST

LOCK_FILE = Path(tempfile.gettempdir()) / "cerberus-team-ports.lock"
HELD_BUFFER = 4096  # bytes, the receive buffer of a held socket (it is never read)


class TeamPorts:
    """`count` team numbers from `first` up whose ports were free, each held bound until `close()` (also a context
    manager). RuntimeError if there are not enough free ports."""

    def __init__(self, count: int = 2, first: int = 1) -> None:
        self._held: list[socket.socket] = []
        numbers: list[int] = []
        with open(LOCK_FILE, "a+b") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
            for team in range(first, NO_TEAM):
                if len(numbers) == count:
                    break
                if _free(TEAM_PORT_BASE + team):
                    self._held.append(_hold(TEAM_PORT_BASE + team))
                    numbers.append(team)
        if len(numbers) < count:
            self.close()
            raise RuntimeError(f"match: no {count} free team-message ports (10000 + team, team {first} up) here")
        self.numbers = tuple(numbers)

    def close(self) -> None:
        """Let the ports go (the players and the team ear that joined them keep theirs)."""
        for sock in self._held:
            sock.close()
        self._held.clear()

    def __enter__(self) -> TeamPorts:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _free(port: int) -> bool:
    """Whether no socket on this machine is bound to `port` (a bind without SO_REUSEADDR succeeds)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind((LOOPBACK_BROADCAST, port))
        except OSError:
            return False
    return True


def _hold(port: int) -> socket.socket:
    """A socket bound to `port` with SO_REUSEADDR (others join it; a probe without it now fails)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, HELD_BUFFER)
    sock.bind((LOOPBACK_BROADCAST, port))
    return sock
