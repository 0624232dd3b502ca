"""The game leaves INITIAL only once every player keeps pace with the world (issue 15: the dead first kick-off).

A player still compiling its kernels answered no frames; the world stopped waiting for it and ran READY, SET and
30 s of PLAYING by while its robot stood, until the referee's game_stuck call.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

from protocol.body_link import RobotLink, WorldStatus
from station.match.players_up import UP_FRAMES, PlayersUp
from station.match.runner import Match
from tests.test_match_world import short_match

ROBOTS = [("red", 1), ("blue", 1)]
STALL = 6.0  # s of wall time a player is stopped: more than the world's LATE_RUN timeouts (3 x 1 s)


def status(answered: dict[tuple[str, int], int], not_waited: int = 0) -> WorldStatus:
    """A WorldStatus with each robot's frames answered (and blue 1's frames not waited for)."""
    robots = tuple(
        RobotLink(c, n, True, "", 1, k + 1, k, 0, 0, 0, None, not_waited if c == "blue" else 0)
        for (c, n), k in answered.items()
    )
    return WorldStatus(0.0, 0, 1.0, 1.0, False, robots)


def test_players_are_up_once_each_answered_frames_in_one_status_interval_and_stay_up() -> None:
    up = PlayersUp(ROBOTS)
    up.see(status({("red", 1): 0, ("blue", 1): 0}))
    assert not up.up and up.lagging == ["blue 1", "red 1"], "one status shows no pace yet"
    up.see(status({("red", 1): UP_FRAMES, ("blue", 1): 1}))
    assert not up.up and up.lagging == ["blue 1"], "blue 1 answered too few frames"
    up.see(status({("red", 1): 2 * UP_FRAMES, ("blue", 1): 1 + UP_FRAMES}, not_waited=5))
    assert not up.up and up.lagging == ["blue 1"], "the world stopped waiting for blue 1 meanwhile"
    up.see(status({("red", 1): 3 * UP_FRAMES, ("blue", 1): 1 + 2 * UP_FRAMES}, not_waited=5))
    assert up.up and up.lagging == []
    up.see(status({("red", 1): 4 * UP_FRAMES}))  # blue 1 gone: the game has started, it stays started
    assert up.up and up.lagging == ["blue 1"]


def test_a_robot_unclaimed_or_missing_is_not_up_and_other_messages_are_ignored() -> None:
    up = PlayersUp(ROBOTS)
    up.see("not a status")
    up.see(status({("red", 1): 0}))
    up.see(status({("red", 1): UP_FRAMES}))
    assert not up.up and up.lagging == ["blue 1"]


def test_the_game_waits_in_initial_for_a_player_that_answers_no_frames(tmp_path: Path) -> None:
    """A player stopped (SIGSTOP) once it drives its robot, as one compiling its kernels: READY begins only after
    it runs again (without the wait, READY began at the world's first frame while it stood)."""
    match = Match(short_match(tmp_path, half=8.0))
    resumed_at: list[float] = []

    def stall_blue() -> None:
        deadline = time.monotonic() + 120.0
        player = None
        while time.monotonic() < deadline:
            player = match._players.get(("blue", 1))  # noqa: SLF001
            if player is not None and player.port and player.process is not None:
                break  # its dock listens: it has claimed its robot, and its first frames are coming
            time.sleep(0.01)
        assert player is not None and player.process is not None
        os.kill(player.process.pid, signal.SIGSTOP)
        time.sleep(STALL)
        resumed_at.append(match.result.game_time)
        os.kill(player.process.pid, signal.SIGCONT)

    stall = threading.Thread(target=stall_blue, daemon=True)
    stall.start()
    result = match.run(progress=lambda _line: None)
    stall.join(timeout=10.0)
    calls = json.loads((tmp_path / "summary.json").read_text())["calls"]
    ready = next(c for c in calls if c["kind"] == "ready")
    assert resumed_at and resumed_at[0] > 2.0, "the world ran on without the stopped player"
    assert ready["time"] >= resumed_at[0], f"READY at {ready['time']} s, the stopped player ran at {resumed_at[0]} s"
    assert result.initial_wait >= STALL / 2
    assert not [c for c in calls if c["kind"] == "players_not_up"]
