"""Team numbers for a match whose team-message ports no other match on this machine uses (issues 15, 17).

Each team's messages are broadcast to the port 10000 + team (protocol/gamecontroller.py's TEAM_PORT_BASE). Two
matches on one machine with the same team numbers hear each other's players: in two model matches started together,
every red player took the other match's reds for mates (only its own number's namesake refused), their role claims
mixed (three times the role news), and each GameController counted both matches' messages, so both red teams went
over the budget and lost their goals. A port is taken by binding it without SO_REUSEADDR, which fails where any
socket is bound (the players and the team ear of another match bind theirs with it), and is atomic: two matches
starting together cannot both take it. Once bound, the socket turns SO_REUSEADDR on, so that our players and team
ear can join it, and `TeamPorts` holds it until `close()` (the match's end). A held socket reads nothing; its
receive buffer is kept small, and the kernel drops what does not fit.
"""

from __future__ import annotations

import socket

from protocol.gamecontroller import NO_TEAM, TEAM_PORT_BASE
from station.match.gc_link import LOOPBACK_BROADCAST

HELD_BUFFER = 4096  # bytes, the receive buffer of a held socket (it is never read)


class TeamPorts:
    """`count` team numbers from `first` up whose ports were free, each held bound until `close()` (also a context
    manager). RuntimeError if there are not enough free ports."""

    def __init__(self, count: int = 2, first: int = 1) -> None:
        self._held: list[socket.socket] = []
        numbers: list[int] = []
        try:
            for team in range(first, NO_TEAM):
                if len(numbers) == count:
                    break
                sock = _take(TEAM_PORT_BASE + team)
                if sock is not None:
                    self._held.append(sock)
                    numbers.append(team)
        except BaseException:
            self.close()
            raise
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


def _take(port: int) -> socket.socket | None:
    """A socket holding `port`, or None if another socket on this machine is bound to it: bound without
    SO_REUSEADDR (the atomic take), then with it turned on (others may join it now; a take still fails)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, HELD_BUFFER)
        sock.bind((LOOPBACK_BROADCAST, port))
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    except OSError:
        sock.close()
        return None
    return sock
