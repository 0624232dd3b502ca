"""The game leaves INITIAL only once every player keeps pace with the world (issue 15: the dead first kick-off).

A player still compiling its kernels answered no frames; the world stopped waiting for it and ran READY, SET and
30 s of PLAYING by while its robot stood, until the referee's game_stuck call.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

from protocol.body_link import RobotLink, WorldStatus
from protocol.messages import WorldTruth
from station.match.players_up import PlayersUp
from station.match.runner import MAX_RESTARTS, Match
from station.player_process import LISTENING, DaemonProcess, WorldProcess, free_port
from tests.test_match_world import short_match

ROBOTS = [("red", 1), ("blue", 1)]
STALL = 6.0  # s of wall time a player is stopped at least: more than the world's LATE_RUN timeouts (3 x 1 s)
RAN_ON = 2.5  # s of game time the world runs on without the stopped player before it resumes (however slowly)


def status(links: dict[tuple[str, int], tuple[int, int, int]], not_waited: int = 0) -> WorldStatus:
    """A WorldStatus with each robot's (frames sent, answered, late), claimed (and blue 1's frames not waited for)."""
    robots = tuple(
        RobotLink(c, n, True, "", 1, frames, answered, late, 0, 0, None, not_waited if c == "blue" else 0)
        for (c, n), (frames, answered, late) in links.items()
    )
    return WorldStatus(0.0, 0, 1.0, 1.0, False, robots)


def test_players_are_up_once_each_answered_the_frames_sent_in_one_status_interval_and_stay_up() -> None:
    up = PlayersUp(ROBOTS)
    up.see(status({("red", 1): (0, 0, 0), ("blue", 1): (0, 0, 0)}))
    assert not up.up and list(up.lagging) == ["blue 1", "red 1"], "one status shows no pace yet"
    up.see(status({("red", 1): (5, 5, 0), ("blue", 1): (5, 3, 2)}))
    assert not up.up and up.lagging == {"blue 1": "3 frames answered of 5 sent, 2 late"}
    up.see(status({("red", 1): (10, 10, 0), ("blue", 1): (10, 8, 2)}, not_waited=5))
    assert not up.up and up.lagging == {"blue 1": "not waited for (5 frames)"}
    up.see(status({("red", 1): (15, 15, 0), ("blue", 1): (15, 13, 2)}, not_waited=5))
    assert up.up and up.lagging == {}
    up.see(status({("red", 1): (20, 20, 0)}))  # blue 1 gone: the game has started, it stays started
    assert up.up and up.lagging == {"blue 1": "not in the world's status"}


def test_a_world_making_one_frame_a_wall_second_has_its_players_up() -> None:
    """A loaded world (4 a side, camera percepts, 2 busy cores) sends a robot 1 frame in a status interval: that
    one answered is keeping pace (a fixed count of 3 frames had every match wait 300 s)."""
    up = PlayersUp(ROBOTS)
    up.see(status({("red", 1): (7, 7, 0), ("blue", 1): (7, 7, 0)}))
    up.see(status({("red", 1): (8, 8, 0), ("blue", 1): (8, 8, 0)}))
    assert up.up and up.lagging == {}


def test_a_player_whose_frame_went_late_or_not_yet_answered_or_none_sent_is_not_up() -> None:
    up = PlayersUp(ROBOTS)
    up.see(status({("red", 1): (0, 0, 0), ("blue", 1): (0, 0, 0)}))
    # red 1: its first frame sent, not answered yet (pipelined: in flight at the status); blue 1: none sent
    up.see(status({("red", 1): (1, 0, 0), ("blue", 1): (0, 0, 0)}))
    assert not up.up and up.lagging == {"blue 1": "no frame sent", "red 1": "0 frames answered of 1 sent, 0 late"}
    up.see(status({("red", 1): (2, 0, 1), ("blue", 1): (1, 1, 0)}))  # red 1 compiling: the world waited in vain
    assert not up.up and up.lagging == {"red 1": "0 frames answered of 1 sent, 1 late"}


def test_a_robot_unclaimed_or_missing_is_not_up_and_other_messages_are_ignored() -> None:
    up = PlayersUp(ROBOTS)
    up.see("not a status")
    up.see(status({("red", 1): (0, 0, 0)}))
    up.see(status({("red", 1): (3, 3, 0)}))
    assert not up.up and up.lagging == {"blue 1": "not in the world's status"}
    unclaimed = RobotLink("blue", 1, False, "limp", 0, 0, 0, 0, 0, 0)
    up.see(WorldStatus(0.0, 0, 1.0, 1.0, False, (*status({("red", 1): (6, 6, 0)}).robots, unclaimed)))
    assert not up.up and up.lagging == {"blue 1": "unclaimed"}


def test_a_robot_dropped_is_not_waited_for() -> None:
    up = PlayersUp(ROBOTS)
    up.see(status({("red", 1): (0, 0, 0)}))
    up.drop(("blue", 1))
    assert not up.up and up.lagging == {"red 1": "no status before"}, "dropped: not lagging, at once"
    up.see(status({("red", 1): (3, 3, 0)}))
    assert up.up and up.lagging == {}
    everyone = PlayersUp(ROBOTS)
    everyone.drop(("red", 1))
    everyone.drop(("blue", 1))
    assert everyone.up, "nobody to wait for"


def test_a_robot_out_for_good_is_dropped_from_the_initial_wait_and_the_lagging_say_why(tmp_path: Path) -> None:
    """A real world with no players (every robot unclaimed): red 1's player exits its last time, so its robot is
    out for good, carried off and never waited for; at the timeout the players_not_up call names blue 1 alone, as
    unclaimed."""
    station_port = free_port()
    extra = ["--station-port", str(station_port), "--red", "1", "--blue", "1", "--wait-players", "2"]
    world = WorldProcess(free_port(), extra=[*extra, "--percepts", "model", "--seed", "3"], quiet=True)
    match = Match(short_match(tmp_path))
    stack: list = []
    world.start()
    try:
        world.wait_listening(60.0)
        match._watch_world(stack, station_port)  # noqa: SLF001
        player = DaemonProcess([sys.executable, "-c", "raise SystemExit(3)"], 0, LISTENING, "red-1", True).start()
        assert player.process is not None and player.process.wait(60.0) == 3
        match._players[("red", 1)] = player  # noqa: SLF001
        match.result.crashes["red 1"] = MAX_RESTARTS - 1
        match._check_processes()  # noqa: SLF001
        assert match.result.crashes["red 1"] == MAX_RESTARTS
        deadline = time.monotonic() + 60.0
        while match.players_up.lagging != {"blue 1": "unclaimed"}:
            assert time.monotonic() < deadline, match.players_up.lagging
            time.sleep(0.1)
        match.players_up_timeout = 0.0
        match._start_when_up(WorldTruth(1.0, 30, (), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))  # noqa: SLF001
        calls = [c["text"] for c in match.result.calls if c["kind"] == "players_not_up"]
        assert len(calls) == 1 and "(lagging: blue 1 (unclaimed))" in calls[0], calls
        assert not [c for c in match.result.calls if c["kind"] == "command_failed"], "carried off and held"
    finally:
        for stop in reversed(stack):
            stop()
        world.stop()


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
        # On a loaded machine the world's frames come slowly: held until it has run on without the player (by
        # game time, not wall time), so that READY would have begun meanwhile without the wait
        ran_on_by = time.monotonic() + 120.0
        while match.result.game_time < RAN_ON and time.monotonic() < ran_on_by:
            time.sleep(0.1)
        resumed_at.append(match.result.game_time)
        os.kill(player.process.pid, signal.SIGCONT)

    stall = threading.Thread(target=stall_blue, daemon=True)
    stall.start()
    result = match.run(progress=lambda _line: None)
    stall.join(timeout=10.0)
    calls = json.loads((tmp_path / "summary.json").read_text())["calls"]
    ready = next(c for c in calls if c["kind"] == "ready")
    assert resumed_at and resumed_at[0] >= RAN_ON, "the world never ran on without the stopped player"
    assert ready["time"] >= resumed_at[0], f"READY at {ready['time']} s, the stopped player ran at {resumed_at[0]} s"
    assert result.initial_wait >= STALL / 2
    assert not [c for c in calls if c["kind"] == "players_not_up"]
