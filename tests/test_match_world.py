"""The officials in the real world: referee calls on positions staged in an Arena, and whole matches of real
cerberus-sim and cerberus-player processes (station/match/runner.py)."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from protocol import field
from sim.arena import Arena, ArenaConfig, RobotId
from station.match.game_controller import STATE_KINDS, GameController, GameSettings
from station.match.referee import MatchReferee, RefereeCall, tell_game
from station.match.rules import FALLEN_TIME, Call
from station.match.runner import Match, MatchConfig

HALF_X = field.FIELD_LENGTH / 2
RED2, BLUE1 = RobotId("red", 2), RobotId("blue", 1)
PLAYING_AT = 0.2  # s, game time the officials' game is PLAYING (READY and SET 0.1 s)


@pytest.fixture()
def world():
    with Arena(ArenaConfig(red=2, blue=1, camera=False, seed=4)) as arena:
        yield arena


def officials() -> tuple[GameController, MatchReferee]:
    """A game in PLAYING from PLAYING_AT on; after a goal it stays in READY (30 s) as the ball is not put back."""
    gc = GameController(GameSettings(ready_time=30.0, set_time=0.1))
    gc.start(0.0)
    gc.all_in_place(0.1)
    gc.update(PLAYING_AT)
    assert gc.state == "PLAYING"
    return gc, MatchReferee()


def judge(arena: Arena, gc: GameController, referee: MatchReferee, seconds: float) -> list[RefereeCall]:
    """Advance the world `seconds` of simulated time in PLAYING, the referee judging every frame and its calls
    carried out on the game, as the match runner does."""
    calls: list[RefereeCall] = []
    judged = 0
    while judged < round(seconds * 30):
        arena.advance()
        truth = arena.truth()
        if truth.time < PLAYING_AT:
            continue  # the officials' game kicks off at PLAYING_AT
        gc.update(truth.time)
        for call in referee.judge(truth, gc):
            calls.append(call)
            tell_game(gc, call)
            if call.ball is not None:
                arena.place_ball(*call.ball)
        judged += 1
    return calls


def test_an_illegal_defender_staged_in_the_world(world: Arena) -> None:
    gc, referee = officials()
    world.place_robot(RED2, -HALF_X + 0.45, 0.1, math.pi)  # red defends the yellow goal (-x): front legs inside
    calls = judge(world, gc, referee, 0.2)
    assert [(c.call, c.colour, c.number) for c in calls if c.kind == "penalty"] == [(Call.ILLEGAL_DEFENDER, "red", 2)]


def test_a_goal_and_a_ball_out_staged_in_the_world(world: Arena) -> None:
    gc, referee = officials()
    for robot in world.robots:  # everyone far from the ball
        world.place_robot(robot, -1.0, -1.2 + 0.6 * world.robots.index(robot), 0.0)
    world.place_ball(-HALF_X + 0.2, 0.1, -1.0, 0.0)  # rolled into the yellow goal, which red defends
    calls = judge(world, gc, referee, 1.0)
    goals = [c for c in calls if c.kind == "goal"]
    assert len(goals) == 1 and goals[0].colour == "blue"  # red kicked off: blue's goal is no kick-off shot
    gc2, referee2 = officials()
    world.place_ball(0.5, field.FIELD_WIDTH / 2 - 0.1, 0.0, 1.0)  # over the side line
    calls = judge(world, gc2, referee2, 2.5)
    outs = [c for c in calls if c.kind == "ball_out"]
    assert len(outs) == 1 and outs[0].ball is not None
    assert abs(outs[0].ball[1]) == pytest.approx(field.FIELD_WIDTH / 2 - 0.4)


def test_a_fallen_robot_not_up_in_10_s_is_taken_out(world: Arena) -> None:
    gc, referee = officials()
    world.place_robot(BLUE1, 1.0, 0.5, math.pi, roll=math.pi / 2)  # lying on its side, nobody helps it up
    world.hold(BLUE1, "limp")
    calls = judge(world, gc, referee, FALLEN_TIME + 1.0)
    assert [(c.call, c.colour, c.number) for c in calls if c.kind == "penalty"] == [
        (Call.REQUEST_FOR_PICKUP, "blue", 1)
    ]


def short_match(tmp_path: Path, **overrides: object) -> MatchConfig:
    settings: dict[str, object] = dict(
        red="cerberus",
        blue="baseline",
        players=1,
        half=12.0,
        ready_time=3.0,
        percepts="model",
        seed=2,
        summary=tmp_path / "summary.json",
        red_team=61,
        blue_team=62,  # team ports no other test uses
    )
    settings.update(overrides)
    return MatchConfig(**settings)  # type: ignore[arg-type]


def test_a_whole_match_plays_both_halves_and_a_crashed_player_is_restarted(tmp_path: Path) -> None:
    match = Match(short_match(tmp_path, record=tmp_path / "record"))
    killed: list[int] = []

    def crash_one() -> None:  # a robot "reboots" during the first half
        while match.gc.state != "PLAYING" and match.gc.state != "FINISHED":
            time.sleep(0.2)
        player = match._players[("blue", 1)]  # noqa: SLF001
        assert player.process is not None
        killed.append(player.process.pid)
        player.kill()

    threading.Thread(target=crash_one, daemon=True).start()
    result = match.run(progress=lambda _line: None)
    assert killed and result.crashes == {"blue 1": 1}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["score"] == result.score and summary["seed"] == 2
    kinds = [(c["source"], c["kind"]) for c in summary["calls"]]
    assert kinds.count(("gamecontroller", "half_time")) == kinds.count(("gamecontroller", "full_time")) == 1
    assert ("match", "crash") in kinds
    states = [c["text"].split(":")[0] for c in summary["calls"] if c["kind"] in STATE_KINDS.values()]
    assert states[:4] == ["READY", "SET", "PLAYING", "READY"] and states[-1] == "FINISHED"
    assert result.team_messages["blue"] == 0, "the baseline team sends no team messages"
    assert result.team_messages["red"] > 0 and 0 < result.largest_message["red"] <= 128, "cerberus talks"
    assert result.dropped_frames >= 0 and not [c for c in summary["calls"] if c["kind"] == "command_failed"]
    assert result.line() == f"red {result.score['red']} : {result.score['blue']} blue"
    assert (tmp_path / "record" / "world.mcap").stat().st_size > 0
    assert any((tmp_path / "record" / "players" / "red-1").iterdir()), "each player records its own log"


def children(pid: int) -> set[int]:
    """The pids of `pid`'s children (Linux /proc)."""
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        found |= {int(c) for c in (task / "children").read_text().split()}
    return found


def test_ctrl_c_stops_every_process_the_match_started(tmp_path: Path) -> None:
    argv = [sys.executable, "-m", "station.cli", "match", "--players", "1", "--half", "60", "--percepts", "model"]
    # Started with SIGINT ignored, as a shell script's background job (a suite run as one) is: the match must set
    # its own handler (issue 15: it did not, and ran on after the SIGINT).
    match = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    assert match.stdout is not None
    try:
        for line in match.stdout:
            if "players starting" in line:
                break
        deadline = time.monotonic() + 60.0  # the players are starting
        while len(started := children(match.pid)) < 3 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert len(started) >= 3, f"the world and two players: {started}"
        match.send_signal(signal.SIGINT)
        match.wait(30.0)
    finally:
        if match.poll() is None:
            match.kill()
    deadline = time.monotonic() + 10.0
    while any(Path(f"/proc/{pid}").exists() and "zombie" not in _state(pid) for pid in started):
        assert time.monotonic() < deadline, f"still running: {[p for p in started if Path(f'/proc/{p}').exists()]}"
        time.sleep(0.2)
    assert match.returncode == 130


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/status").read_text().split("State:")[1].split("\n")[0].lower()
    except (OSError, IndexError):
        return "zombie"
