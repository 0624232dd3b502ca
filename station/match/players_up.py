"""Whether every player of a match keeps pace with the world: the GameController leaves INITIAL only then.

The world starts once every robot is claimed, but a player claims its robot before it has run a frame, and its
first frames compile its numba kernels: on a cold cache, 60 s of wall time and more with four players on two
busy cores. The world does not wait for a player late LATE_RUN frames in a row (sim/server.py), so it ran on:
READY, SET and PLAYING went by while the robots stood, and the referee called game_stuck 30 s into PLAYING at
the first kick-off (issue 15; measured: --players 2, a cold cache, no robot ran until game time 83 s). INITIAL
is the rules' state for this (RULES-2006.md: the robots wait in INITIAL until the game starts).

`PlayersUp.see(status)` reads each WorldStatus (about once a second of wall time). A robot is up when, since the
last status, the world sent it at least one frame, its player answered one at least and none late, and the world
never stopped waiting for it (RobotLink.not_waited: late LATE_RUN frames in a row). Judged against the frames the
world actually sent, not a fixed count: a loaded world makes maybe 1 frame a wall second, and a count of 3 kept
every robot "lagging" for good (issue 15's review). Every robot up in one status: the players are up. A robot
out for good (its player crashed MAX_RESTARTS times: runner.py) is dropped: it is not waited for.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from protocol.body_link import RobotLink, WorldStatus

PLAYERS_UP_TIMEOUT = 300.0  # s of wall time INITIAL waits for the players; then the game starts anyway (said)

Robot = tuple[str, int]  # (colour, number)


@dataclass(frozen=True)
class _Counts:
    """One robot's link figures at one status."""

    frames: int
    answered: int
    late: int
    not_waited: int

    @classmethod
    def of(cls, robot: RobotLink) -> _Counts:
        return cls(robot.frames, robot.answered, robot.late, robot.not_waited)


class PlayersUp:
    """Judges from the world's WorldStatus whether all `robots` (colour, number) have players keeping pace."""

    def __init__(self, robots: list[Robot]) -> None:
        self._robots = frozenset(robots)
        self._dropped: set[Robot] = set()
        self._last: dict[Robot, _Counts] = {}
        # Of the last status: each robot not keeping pace, with why (all, before two statuses came).
        self._lagging: dict[Robot, str] = {key: "no status yet" for key in sorted(self._robots)}
        self._up = False
        self._lock = threading.Lock()  # see() runs on the link's thread, the rest on the officials'

    def see(self, message: object) -> None:
        """Take one WorldStatus (any other message is ignored); once up, stays up."""
        if not isinstance(message, WorldStatus):
            return
        now = {(r.colour, r.number): r for r in message.robots if (r.colour, r.number) in self._robots}
        with self._lock:
            last, dropped = self._last, set(self._dropped)
        lagging: dict[Robot, str] = {}
        for key in sorted(self._robots - dropped):
            why = _lag(now.get(key), last.get(key))
            if why:
                lagging[key] = why
        with self._lock:
            self._last = {key: _Counts.of(robot) for key, robot in now.items()}
            self._lagging = lagging
            self._up = self._up or not lagging

    def drop(self, robot: Robot) -> None:
        """Wait no more for `robot`: its player is out for good (its robot held limp, never claimed again)."""
        with self._lock:
            self._dropped.add(robot)

    @property
    def up(self) -> bool:
        """Every robot's player (but those dropped) kept pace over one status interval (so far, at least once)."""
        with self._lock:
            return self._up or self._robots <= self._dropped

    @property
    def lagging(self) -> dict[str, str]:
        """The robots ("red 2") not keeping pace at the last status, each with why; none dropped."""
        with self._lock:
            return {f"{c} {n}": why for (c, n), why in self._lagging.items() if (c, n) not in self._dropped}


def _lag(robot: RobotLink | None, before: _Counts | None) -> str:
    """Why `robot` did not keep pace since the status before (`before`: its figures then); "" if it did."""
    if robot is None:
        return "not in the world's status"
    if not robot.claimed:
        return "unclaimed"
    if before is None:
        return "no status before"
    after = _Counts.of(robot)
    if after.not_waited != before.not_waited:
        return f"not waited for ({after.not_waited - before.not_waited} frames)"
    sent, answered, late = after.frames - before.frames, after.answered - before.answered, after.late - before.late
    if sent < 1:
        return "no frame sent"
    if answered < 1 or late > 0:
        return f"{answered} frames answered of {sent} sent, {late} late"
    return ""
