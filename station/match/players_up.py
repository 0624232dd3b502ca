"""Whether every player of a match keeps pace with the world: the GameController leaves INITIAL only then.

The world starts once every robot is claimed, but a player claims its robot before it has run a frame, and its
first frames compile its numba kernels: on a cold cache, 60 s of wall time and more with four players on two
busy cores. The world does not wait for a player late LATE_RUN frames in a row (sim/server.py), so it ran on:
READY, SET and PLAYING went by while the robots stood, and the referee called game_stuck 30 s into PLAYING at
the first kick-off (issue 15; measured: --players 2, a cold cache, no robot ran until game time 83 s). INITIAL
is the rules' state for this (RULES-2006.md: the robots wait in INITIAL until the game starts).

`PlayersUp.see(status)` reads each WorldStatus (about once a second of wall time): a robot is up when its player
answered at least UP_FRAMES frames since the last status and the world never stopped waiting for it meanwhile
(RobotLink.not_waited: late LATE_RUN frames in a row). Every robot up in one status: the players are up.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from protocol.body_link import RobotLink, WorldStatus

UP_FRAMES = 3  # frames a player answers in one status interval (about 1 s of wall time) to keep pace (a slow
# world makes fewer than 10 frames a wall second with 8 players; a compiling player answers none)
PLAYERS_UP_TIMEOUT = 300.0  # s of wall time INITIAL waits for the players; then the game starts anyway (said)


@dataclass(frozen=True)
class _Counts:
    """One robot's link figures at one status."""

    answered: int
    not_waited: int

    @classmethod
    def of(cls, robot: RobotLink) -> _Counts:
        return cls(robot.answered, robot.not_waited)


class PlayersUp:
    """Judges from the world's WorldStatus whether all `robots` (colour, number) have players keeping pace."""

    def __init__(self, robots: list[tuple[str, int]]) -> None:
        self._robots = frozenset(robots)
        self._last: dict[tuple[str, int], _Counts] = {}
        self._lagging: list[str] = [f"{c} {n}" for c, n in sorted(self._robots)]  # of the last status
        self._up = False
        self._lock = threading.Lock()  # see() runs on the link's thread, up and lagging on the officials'

    def see(self, message: object) -> None:
        """Take one WorldStatus (any other message is ignored); once up, stays up."""
        if not isinstance(message, WorldStatus):
            return
        now = {(r.colour, r.number): r for r in message.robots if (r.colour, r.number) in self._robots}
        lagging = []
        for key in sorted(self._robots):
            robot, before = now.get(key), self._last.get(key)
            if robot is None or not robot.claimed or before is None or not _kept_pace(before, _Counts.of(robot)):
                lagging.append(f"{key[0]} {key[1]}")
        with self._lock:
            self._last = {key: _Counts.of(robot) for key, robot in now.items()}
            self._lagging = lagging
            self._up = self._up or not lagging

    @property
    def up(self) -> bool:
        """Every robot's player kept pace over one status interval (so far, at least once)."""
        with self._lock:
            return self._up

    @property
    def lagging(self) -> list[str]:
        """The robots ("red 2") not keeping pace at the last status (all, before two statuses came)."""
        with self._lock:
            return list(self._lagging)


def _kept_pace(before: _Counts, after: _Counts) -> bool:
    return after.answered - before.answered >= UP_FRAMES and after.not_waited == before.not_waited
