"""The match station's parts: its panels fed with messages directly (a real viser server), the officials' feed
on a real socket, the world's pause, step and resume on a real world, and the station linked to both."""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from player.planner.inputs import PlannerInputs
from player.planner.planner import MultiLayerPlanner
from player.planner.team_view import MateState
from protocol.body_link import RobotLink, WorldStatus
from protocol.log_format import LogError
from protocol.log_reader import LogReader
from protocol.log_writer import LogWriter
from protocol.messages import (
    Command,
    CommandResult,
    Environment,
    EnvironmentObject,
    GameState,
    MatchCall,
    MatchPenalty,
    MatchRobot,
    MatchState,
    PlannerState,
    PlayerStatus,
    Pose2D,
    PoseEstimate,
    RobotTruth,
    TextLog,
    WorldTruth,
)
from protocol.teammessage import TeamMessage
from sim.arena import ArenaConfig
from sim.server import WorldOptions
from station.link import PlayerLink
from station.match.game_controller import GameController, GameSettings
from station.match.match_feed import MatchFeed
from station.match.match_recording import MatchRecording, new_recording_directory
from station.match.rules import Call
from station.match.runner import Match, MatchConfig
from station.match_replay import player_log
from station.match_station import MatchStationApp
from station.panels.field import FieldView
from station.panels.match import BallBeliefs, GameBoard, TeamTable, WorldRobots, parse_robot_name, robot_name
from station.player_process import PlayerProcess, free_port
from tests.rigs import private_gc, viser_server
from tests.test_world_server import command, truths
from tests.world_rig import RunningWorld, latest

pytestmark = pytest.mark.timeout(120)


def wait_until(condition: Callable[[], object], within: float) -> bool:
    """Whether `condition()` came true within `within` s (looked at every 50 ms)."""
    deadline = time.monotonic() + within
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def planner_states(recording: MatchRecording, key: tuple[str, int]) -> int:
    """How many of robot `key`'s planner states `recording` has written into its log so far."""
    return recording.written(key).get(PlannerState.TYPE, 0)


def match_state(**changes: object) -> MatchState:
    values: dict[str, object] = dict(
        time=42.0,
        state="PLAYING",
        first_half=False,
        secs_remaining=75.2,
        kicking="blue",
        score=(2, 1),
        messages_left=(1100, 990),
        penalties=(MatchPenalty("blue", 3, "illegal defender", 17.4),),
        calls=(
            MatchCall(30.0, "referee", "goal", "ball over the sky-blue goal line <between the posts>"),
            MatchCall(35.5, "referee", "penalty", "blue 3 in its own penalty area"),
        ),
        robots=(
            MatchRobot(
                "red",
                1,
                "127.0.0.1:1",
                role="goalie",
                ball_age=0.2,
                messages=40,
                message_rate=1.8,
                last_message_age=0.3,
            ),  # fmt: skip
            MatchRobot("blue", 3, "127.0.0.1:2", role="defender", ball_age=4.0, messages=9, last_message_age=2.0),
            MatchRobot("blue", 4, "", restarts=1),
        ),
    )
    values.update(changes)
    return MatchState(**values)  # type: ignore[arg-type]


def robot_truth(colour: str, number: int, x: float, y: float) -> RobotTruth:
    return RobotTruth(colour, number, Pose2D(x, y, 0.5), 0.12, 0.0, 0.2, False)


# --- the panels, fed directly ---------------------------------------------------------------------------------


def test_the_game_board_shows_score_half_clock_kick_off_penalties_and_calls_with_reasons():
    with viser_server() as server:
        board = GameBoard(server)
        assert "waiting" in board.content
        board.handle(match_state())
        board.render()
        html = board.content
    assert "PLAYING" in html and "<b>2 : 1</b>" in html
    assert "second half" in html and "1:16 left" in html and "kick-off <b>blue</b>" in html
    assert "blue 3" in html and "illegal defender" in html and ">17<" in html
    assert "&lt;between the posts&gt;" in html, "a reason is shown, escaped"
    assert html.index("blue 3 in its own") < html.index("sky-blue goal line"), "newest call first"


def test_the_team_table_has_a_row_per_robot_and_the_picked_robots_details():
    with viser_server() as server:
        team = TeamTable(server)
        link = RobotLink("red", 1, True, "", 1, 400, 380, 20, 0, 0, 4.0)
        team.handle(WorldStatus(10.0, 300, 1.0, 5.0, False, (link,)))
        team.handle(match_state())
        team.handle(PlannerState(1.0, "PLAYING", "goalie", "goalie", "clear_ball", 1.5, "success"))
        team.render()
        unpicked = team.content
        team.select(("red", 1))
        team.handle(PlannerState(1.0, "PLAYING", "goalie", "goalie", "clear_ball", 1.5, "success"))
        team.handle(PlayerStatus(1.0, 30, 30.0, 1.0, 3.25, 2, 0, 1))
        team.render()
        picked = team.content
        team.select(("blue", 3))  # the old robot's details go with it
        team.render()
        other = team.content
    rows = picked.count("<tr>") - 1
    assert rows == 3, "a row per robot"
    assert "goalie" in picked and "defender" in picked
    assert "clear_ball" not in unpicked, "the action of a robot not picked is not known (it sends nothing)"
    assert "clear_ball" in picked and "3.2" in picked and "0 +2" in picked, "action, Core ms, crashes"
    assert "20 (5%)" in picked, "link lateness from the world's status"
    assert ">yes<" in picked and ">no<" in picked, "sees the ball, from its team message's ball age"
    assert ">1100<" in picked and ">990<" in picked, "the team's message budget left"
    assert "clear_ball" not in other and "<b>blue 3</b>" in other


def test_the_field_draws_every_robot_of_the_world_in_its_colour_and_rings_the_picked_one():
    with viser_server() as server:
        field = FieldView(server)
        robots = WorldRobots(server, field)
        robots.select(("blue", 2))
        truth = WorldTruth(
            1.0, 30, (robot_truth("red", 1, -1.0, 0.0), robot_truth("blue", 2, 1.0, 0.5)), (0.3, -0.2, 0.04), (0, 0, 0)
        )
        robots.handle(truth)
        robots.render()
        drawn = robots.robots
        assert set(drawn) == {("red", 1), ("blue", 2)}
        assert tuple(drawn[("blue", 2)].position[:2]) == pytest.approx((1.0, 0.5))
        assert tuple(robots.ring.position[:2]) == pytest.approx((1.0, 0.5)) and robots.ring.visible
        assert tuple(field.ball.position[:2]) == pytest.approx((0.3, -0.2)) and field.ball.visible


def test_a_robots_button_under_the_team_table_picks_it():
    picked: list[tuple[str, int]] = []
    with viser_server() as server:
        team = TeamTable(server, on_pick=picked.append)
        assert not team.buttons.visible, "no robots, no buttons"
        team.handle(match_state())
        team.render()
        assert tuple(team.buttons.options) == ("red 1", "blue 3", "blue 4") and team.buttons.visible
        team.buttons.value = "blue 3"  # as a click does: the callback reads it on viser's event loop
        assert wait_until(lambda: picked == [("blue", 3)], 5.0)
        team.buttons.value = "blue 4"
        assert wait_until(lambda: picked == [("blue", 3), ("blue", 4)], 5.0)


def test_the_ball_beliefs_are_drawn_on_the_field_in_the_players_frame():
    """A robot of the team defending the sky-blue goal: its frame is the field turned half a turn."""
    with viser_server() as server:
        beliefs = BallBeliefs(server, root="/beliefs")
        beliefs.handle(PoseEstimate(1.0, 1.0, 0.5, 0.0, 0.9, "sloc", defending="skyblue"))  # at (-1, -0.5), facing -x
        ball = EnvironmentObject("ball", "ball", 0.5, 0.0, 0.9, 10, 0.2)  # 0.5 m straight ahead
        beliefs.handle(Environment(1.0, 30, (ball,)))
        beliefs.handle(PlannerState(1.0, "PLAYING", "attacker", "attacker", "go_to_ball", 0.5, "", (), (2.0, -1.0), 2))
        beliefs.render()
        assert beliefs.me_ball.visible and tuple(beliefs.me_ball.position[:2]) == pytest.approx((-1.5, -0.5))
        assert beliefs.team_ball.visible and tuple(beliefs.team_ball.position[:2]) == pytest.approx((-2.0, 1.0))
        line = beliefs.content
        assert "team ball (-2.00, +1.00) m from 2 mate(s)" in line and "ME ball (-1.50, -0.50)" in line
        beliefs.handle(PlannerState(2.0, "PLAYING", "attacker", "attacker", "search", 0.5, ""))
        beliefs.render()
        assert not beliefs.team_ball.visible and "no team ball" in beliefs.content and "ME ball" in beliefs.content
        beliefs.forget()  # another robot picked
        assert not beliefs.me_ball.visible and "ME ball (" not in beliefs.content


def test_the_planner_monitor_carries_the_team_ball():
    planner = MultiLayerPlanner()
    pose = PoseEstimate(1.0, -1.0, 0.0, 0.0, 0.9, "sloc")
    told = TeamMessage(7, 3, confidence=0.9, ball_x=1.0, ball_y=0.5, ball_age=0.1, ball_confidence=0.9)
    planner.step(PlannerInputs(1.0, GameState("PLAYING"), pose=pose, number=2, mates=(MateState(told, 0.2),)))
    assert planner.state is not None and planner.state.team_ball == pytest.approx((1.0, 0.5))
    assert planner.state.team_ball_mates == 1
    planner.step(PlannerInputs(1.1, GameState("PLAYING"), pose=pose, number=2))
    assert planner.state.team_ball is None and planner.state.team_ball_mates == 0, "no mate heard: none"


def test_robot_names_go_both_ways_and_anything_else_is_no_robot():
    assert parse_robot_name(robot_name(("blue", 4))) == ("blue", 4)
    for junk in ("none", "green 2", "red two", "", "red 2 3"):
        assert parse_robot_name(junk) is None


# --- the officials' feed on a real socket -----------------------------------------------------------------------


def test_the_feed_streams_the_game_controllers_state_the_calls_and_the_docks():
    gc = GameController(GameSettings(players=2, half=60.0))
    gc.start(0.0)
    gc.penalise("blue", 2, Call.ILLEGAL_DEFENDER, 1.0, "in its own penalty area")
    calls = [{"time": 1.0, "source": "referee", "kind": "penalty", "text": "blue 2 in its own penalty area"}]
    docks = {("red", 1): "127.0.0.1:5001", ("blue", 2): "127.0.0.1:5002"}
    with MatchFeed().start() as feed:
        received: list[MatchState] = []
        with PlayerLink("127.0.0.1", feed.port, streams={MatchState.TYPE: 10.0}) as link:
            link.add_handler(MatchState.TYPE, received.append)
            assert link.wait_connected(10)
            deadline = time.monotonic() + 10
            while not received and time.monotonic() < deadline:
                feed.publish(feed.state(3.0, gc, calls, docks, lambda colour, number: 0))
                time.sleep(0.05)
    assert received, "the feed sent a MatchState"
    state = received[-1]
    assert state.state == "READY" and state.kicking == "red" and state.score == (0, 0)
    assert [(p.colour, p.number, p.call) for p in state.penalties] == [("blue", 2, "illegal defender")]
    assert state.penalties[0].secs_left == pytest.approx(gc.settings.penalty_time - 2.0)
    assert state.calls[-1].text == "blue 2 in its own penalty area"
    assert {(r.colour, r.number): r.dock for r in state.robots} == docks


def test_the_feed_runs_the_commands_it_is_given_on_the_callers_thread_and_refuses_with_a_reason():
    asked: list[str] = []
    threads: list[int] = []

    def start() -> tuple[str, object]:
        asked.append("start")
        threads.append(threading.get_ident())
        return "recording into x", {"directory": "x"}

    def stop() -> tuple[str, object]:
        raise ValueError("not recording (record_start first)")

    with MatchFeed(commands={"record_start": start, "record_stop": stop}).start() as feed:
        with PlayerLink("127.0.0.1", feed.port, streams={}) as link:
            assert link.wait_connected(10)
            assert {"record_start", "record_stop"} <= set(link.welcome.commands)
            answers: list[object] = []
            for name in ("record_start", "record_stop"):
                asking = threading.Thread(target=lambda name=name: answers.append(link.command(name, {}, 5.0)))
                asking.start()
                while asking.is_alive():
                    feed.answer()  # the runner's loop
                    time.sleep(0.02)
    assert asked == ["start"]
    assert threads == [threading.get_ident()], "run by answer(), on the thread that called it"
    assert answers[0].ok and answers[0].value == {"directory": "x"}
    assert not answers[1].ok and "not recording (record_start first)" in answers[1].text


def test_a_recording_started_part_way_records_the_world_and_each_player_through_its_dock(tmp_path):
    """A real player (its own world, no camera) recorded through its dock, and the world's messages written:
    the directory replays (world.mcap opens, the player's log is found and holds its planner's states)."""
    player = PlayerProcess(0, seed=3, extra=[*private_gc(), "--no-camera"], quiet=True).start()
    try:
        port = player.wait_listening(90.0)
        directory = new_recording_directory(tmp_path)
        assert directory.name.startswith("match-") and new_recording_directory(tmp_path) != directory
        recording = MatchRecording(directory, {"match": "{}"}, players_record_themselves=False)
        recording.follow({("red", 2): "", ("blue", 1): ""})  # not listening yet: nothing linked
        recording.follow({("red", 2): f"127.0.0.1:{port}"})
        for frame in range(60):
            recording.write(
                WorldTruth(frame / 30.0, frame, (robot_truth("red", 2, 0.0, 0.0),), (0, 0, 0.04), (0, 0, 0))
            )
        recording.write(match_state(robots=(MatchRobot("red", 2, f"127.0.0.1:{port}"),)))
        assert wait_until(lambda: planner_states(recording, ("red", 2)) >= 5, 60.0), "recorded through its dock"
        assert recording.close() == directory and not recording.recording
        recording.close()  # twice is safe
    finally:
        player.stop()
    with LogReader(directory / "world.mcap") as world:
        assert world.positions(WorldTruth.TYPE).size == 60 and world.positions(MatchState.TYPE).size == 1
    with LogReader(player_log(directory, "red", 2)) as log:
        assert log.positions(PlannerState.TYPE).size >= 5, "the player's planner states, through its dock"
    with MatchStationApp(None, port=0, replay=directory) as app:
        assert app.match_replay is not None


def test_the_runner_records_from_the_stations_command_into_a_new_directory_and_keeps_a_record_recording(tmp_path):
    """The runner's record_start and record_stop, as the officials' feed runs them (no match played: no players,
    so the world's log alone; a whole match is recorded from the page in test_browser_match.py)."""
    match = Match(MatchConfig(players=1, record_into=tmp_path / "logs"))

    def run(name: str) -> CommandResult:
        return match.feed.commands.execute(Command(1, name))

    assert "not recording" in run("record_stop").text
    started = run("record_start")
    assert started.ok and "recording into" in started.text and "--replay-match" in started.text
    directory = Path(started.value["directory"])
    assert directory.parent == (tmp_path / "logs").resolve() and directory.name.startswith("match-")
    again = run("record_start")
    assert again.ok and "already recording" in again.text and again.value["directory"] == str(directory)
    stopped = run("record_stop")
    assert stopped.ok and stopped.value["directory"] == str(directory) and match.recording is None
    assert "finishing" in stopped.text, "answered at once: the logs are closed on a thread of their own"
    match._close_recording()  # the match's end waits for it
    with LogReader(directory / "world.mcap") as world:
        lines = [world.get(int(i)).message.text for i in world.positions(TextLog.TYPE)]
    assert lines == [f"recording: started into {directory}", f"recording: stopped into {directory}"]

    match.recording = MatchRecording(tmp_path / "whole", {}, players_record_themselves=True)  # --record DIR
    refused = run("record_stop")
    assert not refused.ok and "asked by --record: it runs to the end" in refused.text and match.recording
    match.recording.close()


def test_a_recording_directory_is_absolute_wherever_the_runner_was_started(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    match = Match(MatchConfig(players=1, record_into=Path("logs")))  # relative, as --record-into logs
    started = match.feed.commands.execute(Command(1, "record_start"))
    directory = Path(started.value["directory"])
    assert directory.is_absolute() and directory.parent == tmp_path.resolve() / "logs"
    assert str(directory) in started.text, "the page is told the absolute path"
    match._close_recording()


@pytest.mark.timeout(300)
def test_the_officials_carry_on_through_a_freeze_frame_and_record_closing_the_logs_off_their_loop(tmp_path, caplog):
    """The runner's loop on a real world (1 v 1, model percepts, paced to the wall clock) and a real player (its
    own world, no camera) that a station-started recording follows through its dock:
    - paused for three times the world's silence, the match goes on (the world says `paused`), and a recording
      started meanwhile is in the MatchState the station receives;
    - the player exits, the runner restarts it on a new dock, and the recording links to that one;
    - record_stop answers at once ("finishing"), the logs are closed on a thread of their own (the officials'
      loop judges the world's frames meanwhile), and the player's log holds its planner's states;
    - the world gone, the loop ends: the world is stuck."""
    caplog.set_level(logging.INFO, logger="station.match.recording")
    player = PlayerProcess(0, seed=3, extra=[*private_gc(), "--no-camera"], quiet=True).start()
    match = Match(MatchConfig(players=1, record_into=tmp_path))
    match.world_silence = 1.0  # s
    stack: list[Callable[[], None]] = []
    errors: list[BaseException] = []
    states: list[MatchState] = []
    key = ("red", 1)

    def play() -> None:
        try:
            match._play(lambda _text: None)
        except BaseException as exc:  # noqa: BLE001  (the test reads it)
            errors.append(exc)

    loop = threading.Thread(target=play, name="officials")
    try:
        first_dock = f"127.0.0.1:{player.wait_listening(90.0)}"
        options = WorldOptions(percepts="model", wait_players=0, realtime=True)
        with RunningWorld(ArenaConfig(red=1, blue=1, camera=False), options) as world:
            udp = socket.SOCK_DGRAM
            match._start_officials(stack, free_port(kind=udp), free_port(kind=udp))
            match._watch_world(stack, world.server.station_port)
            match._players[key] = player
            loop.start()
            with PlayerLink("127.0.0.1", match.feed.port, streams={MatchState.TYPE: 10.0}) as station:
                station.add_handler(MatchState.TYPE, states.append)
                assert station.wait_connected(10)
                assert wait_until(lambda: states, 20.0), "the officials feed the station"
                coach = world.station({})
                assert command(coach, "pause").ok
                time.sleep(3 * match.world_silence)
                assert loop.is_alive() and not errors, f"a paused world is not stuck: {errors}"
                started = station.command("record_start", {}, 5.0)  # answered while paused
                assert started.ok, started.text
                directory = started.value["directory"]
                assert wait_until(lambda: states[-1].recording == directory, 5.0), "fed while paused"
                time.sleep(2 * match.world_silence)
                assert loop.is_alive() and not errors, f"a paused world is still not stuck: {errors}"
                assert command(coach, "resume").ok

                recording = match.recording
                assert recording is not None and wait_until(lambda: recording.linked_dock(key) == first_dock, 10.0)
                player.stop()  # the runner restarts it, on a new dock
                assert wait_until(lambda: match.result.crashes.get("red 1") == 1, 10.0), f"counted: {errors}"
                new_dock = lambda: f"127.0.0.1:{player.port}"  # noqa: E731
                assert wait_until(lambda: recording.linked_dock(key) == new_dock() != first_dock, 90.0)

                before = planner_states(recording, key)
                assert wait_until(lambda: planner_states(recording, key) >= before + 5, 60.0), "the restarted one's"
                stopped = station.command("record_stop", {}, 5.0)
                assert stopped.ok and "finishing" in stopped.text, stopped.text
                assert wait_until(lambda: not recording.recording and states[-1].recording == "", 30.0)
                # Which thread, not the frames dropped meanwhile: a loaded machine drops some whoever closes the logs.
                closed = f"match: recorded into {directory}"
                closers = [r.threadName for r in caplog.records if r.getMessage() == closed]
                assert closers and loop.name not in closers, f"the logs closed off the officials' loop: {closers}"
                coach.close()
            assert loop.is_alive() and not errors
        loop.join(30.0)  # the world gone: no frame, no answer to status
        assert not loop.is_alive() and errors and "the world is stuck" in str(errors[0])
    finally:
        match.gc.state = "FINISHED"  # ends the loop if an assertion left it running
        if loop.ident is not None:
            loop.join(10.0)
        for stop in reversed(stack):
            stop()
        match._close_recording()
        player.stop()
    with LogReader(player_log(Path(directory), "red", 1)) as log:
        assert log.positions(PlannerState.TYPE).size >= 5, "the player's states, through both docks"


def test_a_world_resumed_since_the_last_look_has_a_silence_to_send_a_frame_before_it_is_stuck():
    """The officials look at a silent world's status once a silence: a world paused at the last look and running
    now was resumed since, maybe a moment ago (a freeze frame's end, CI's flake): looked at again after another
    silence; running at two looks with no frame between, it is stuck."""
    options = WorldOptions(percepts="model", wait_players=0)
    with RunningWorld(ArenaConfig(red=1, blue=1, camera=False), options) as world:
        match = Match(MatchConfig(players=1))
        stack: list[Callable[[], None]] = []
        coach = world.station({})
        try:
            match._watch_world(stack, world.server.station_port)
            assert command(coach, "pause").ok
            assert match._check_paused(was_paused=False), "paused: not stuck"
            assert match._check_paused(was_paused=True), "still paused"
            assert command(coach, "resume").ok
            assert not match._check_paused(was_paused=True), "resumed since the last look: not stuck yet"
            with pytest.raises(RuntimeError, match=r"(?s)and not paused \(.*\): the world is stuck"):
                match._check_paused(was_paused=False)
        finally:
            coach.close()
            for stop in reversed(stack):
                stop()


# --- the world's pause, step and resume ---------------------------------------------------------------------------


def test_a_paused_world_sends_nothing_steps_one_frame_at_a_time_and_resumes():
    options = WorldOptions(percepts="model", wait_players=0)
    with RunningWorld(ArenaConfig(red=1, blue=1, camera=False), options) as world:
        station = world.station({WorldTruth.TYPE: 1000.0})
        truths(station, 2)
        refused = command(station, "step")
        assert not refused.ok and "pause it first" in refused.text
        paused = command(station, "pause")
        assert paused.ok
        last = latest(station, WorldTruth, 0.5)  # frames in flight when it paused
        assert latest(station, WorldTruth, 0.5) is None, "a paused world sends no frames"
        assert command(station, "status").value["paused"] is True
        assert command(station, "step").ok
        (stepped,) = truths(station, 1)
        assert stepped.frame == (last.frame if last is not None else paused.value["frame"] - 1) + 1
        assert latest(station, WorldTruth, 0.5) is None, "one frame, then paused again"
        too_many = command(station, "step", frames=1000)
        assert not too_many.ok and "1..30" in too_many.text
        assert command(station, "place_ball", x=0.5, y=0.5).ok, "commands are served while paused"
        assert command(station, "resume").ok
        assert len(truths(station, 3)) == 3 and world.alive
        station.close()


# --- the station on a real world and a real feed ---------------------------------------------------------------------


def test_the_match_station_shows_the_world_and_the_game_and_sends_the_coachs_commands():
    options = WorldOptions(percepts="model", wait_players=0)
    gc = GameController(GameSettings(players=1, half=60.0))
    with RunningWorld(ArenaConfig(red=1, blue=1, camera=False), options) as world, MatchFeed().start() as feed:
        docks = {("red", 1): "", ("blue", 1): ""}
        with MatchStationApp(("127.0.0.1", world.server.station_port), ("127.0.0.1", feed.port), port=0) as app:
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and (len(app.robots.robots) < 2 or "READY" not in app.board.content):
                if gc.state == "INITIAL":
                    gc.start(0.0)
                    gc.penalise("blue", 1, Call.PLAYER_PUSHING, 1.0, "pushed red 1")
                feed.publish(feed.state(3.0, gc, [], docks, lambda colour, number: 0))
                time.sleep(0.1)
            assert set(app.robots.robots) == {("red", 1), ("blue", 1)}
            assert "<b>0 : 0</b>" in app.board.content and "player pushing" in app.board.content
            assert list(app.pick.options) == ["none", "red 1", "blue 1"]
            app.team.buttons.value = "blue 1"  # its button under the team table, as a click: the dropdown follows
            assert wait_until(lambda: app.selected == ("blue", 1), 5.0)
            assert app.pick.value == "blue 1" and app.selected == ("blue", 1) and app.team.selected == ("blue", 1)
            result = app.world_command("place_ball", x=-1.0, y=0.4)
            assert result is not None and result.ok
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and abs(app.ui.field.ball.position[0] + 1.0) > 0.05:
                time.sleep(0.1)
            assert tuple(app.ui.field.ball.position[:2]) == pytest.approx((-1.0, 0.4), abs=0.05)
            app.place_target.value = "blue 1"
            app.drag.value = True  # a handle on blue 1, where the world has it
            assert app.gizmo.visible and tuple(app.gizmo.position[:2]) == pytest.approx(
                app.robots.where(("blue", 1))[:2], abs=0.01
            )
            app.gizmo.position = (0.5, -0.6, 0.05)
            app.dropped()  # as a user lets the handle go
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and abs(app.robots.where(("blue", 1))[0] - 0.5) > 0.05:
                time.sleep(0.1)
            assert app.robots.where(("blue", 1))[:2] == pytest.approx((0.5, -0.6), abs=0.05)
            app.drag.value = False
            assert not app.gizmo.visible
            app.pick.value = "red 1"  # no dock known yet: the tabs say so
            assert "dock is not known" in app.ui.connection.content


def unanswered_station() -> MatchStationApp:
    """A live match station whose world and officials do not answer (its links keep trying): its own parts."""
    return MatchStationApp(("127.0.0.1", free_port()), ("127.0.0.1", free_port()), port=0)


def test_quick_picks_one_after_another_leave_the_link_the_tabs_the_ring_and_the_table_on_one_robot():
    with unanswered_station() as app:
        app._learn_docks(match_state())  # red 1 at :1, blue 3 at :2 (nothing listens: the links keep trying)
        for _ in range(10):
            picks = [threading.Thread(target=app.select, args=(k,)) for k in (("red", 1), ("blue", 3))]
            for pick in picks:
                pick.start()
            for pick in picks:
                pick.join(10.0)
            shown = app.selected
            assert shown is not None and app.player is not None and app.player.running, "linked, and started"
            assert f"{app.player.host}:{app.player.port}" == app._docks[shown]
            assert app.team.selected == shown and app.robots._selected == shown


def test_the_dropdown_names_the_robot_shown_when_its_options_are_learnt():
    with unanswered_station() as app:
        app.select(("red", 1))  # picked (by a click on the field) before the officials named its dock
        assert app.pick.value == "none"
        app._learn_docks(match_state())
        assert app.pick.value == "red 1" and app.selected == ("red", 1)


def test_the_recording_line_says_how_much_play_it_holds_finishing_and_what_was_dropped():
    with unanswered_station() as app:
        app._show_recording(match_state(time=30.0, recording="/logs/match-1"))
        assert "0 s of play so far" in app._recording_html.content
        app._show_recording(match_state(time=42.4, recording="/logs/match-1", recording_dropped=7))
        live = app._recording_html.content
        app._show_recording(match_state(recording="/logs/match-1", recording_finishing=True, recording_dropped=7))
        finishing = app._recording_html.content
    assert "recording" in live and "/logs/match-1" in live and "7 player messages dropped" in live
    assert "12 s of play so far" in live, "the game time since the page saw the recording begin"
    assert "finishing" in finishing and "/logs/match-1" in finishing


# --- a match recording -----------------------------------------------------------------------------------------------


TEAM_BALL_RECORDED = (1.0, 1.0)  # m, where red 1's mates see the ball in the recorded match (its frame is the field's)


def record_match(directory: Path) -> None:
    """A short match recording as `cerberus match --record` writes it: the world's log (truth at 30 Hz, the
    officials' MatchState at 2 Hz and their lines), red 1's own log (its estimate and its planner's states, with
    the team ball); blue 1's log is missing."""
    with LogWriter(directory / "world.mcap") as world:
        for frame in range(300):  # 10 s
            t = frame / 30.0
            ball = (-1.0 + 0.2 * t, 0.0, 0.042)
            robots = (robot_truth("red", 1, -0.5, 0.0), robot_truth("blue", 1, 0.1 * t, 1.0))
            world.write(WorldTruth(t, frame, robots, ball, (0.2, 0.0, 0.0)))
            if frame % 15 == 0:
                score = (1, 0) if t >= 4.0 else (0, 0)
                penalties = (MatchPenalty("blue", 1, "player pushing", 30.0 - (t - 7.0)),) if t >= 7.0 else ()
                world.write(match_state(time=t, score=score, penalties=penalties, calls=(), robots=(
                    MatchRobot("red", 1, "127.0.0.1:1"), MatchRobot("blue", 1, "127.0.0.1:2"))))  # fmt: skip
            if frame == 120:
                world.write(TextLog(t, "INFO", "match.gamecontroller", "goal: red scores: ball over the line"))
            if frame == 210:
                world.write(TextLog(t, "INFO", "match.gamecontroller", "penalty: blue 1: player pushing (pushed)"))
    (directory / "players" / "red-1").mkdir(parents=True)
    with LogWriter(directory / "players" / "red-1" / "2026-12-17T10-00-00.mcap") as player:
        for frame in range(300):
            t = frame / 30.0
            player.write(PoseEstimate(t, -0.5, 0.0, 0.0, 0.9, "sloc"))
            player.write(
                PlannerState(t, "PLAYING", "goalie", "goalie", f"action{frame}", 0.0, "", (), TEAM_BALL_RECORDED, 1)
            )


def test_a_match_recording_replays_as_one_timeline_with_seeks_to_a_goal_and_a_penalty(tmp_path):
    record_match(tmp_path)
    with MatchStationApp(None, port=0, replay=tmp_path) as app:
        controls = app.replay_controls
        kinds = [event.kind for event in app.match_replay.events]
        assert kinds == ["goal", "penalty"]
        controls.seek_event(0)  # the goal, at 4 s
        assert app.match_replay.time == pytest.approx(4.0, abs=0.05)
        app.board.render()
        assert "<b>1 : 0</b>" in app.board.content
        app.robots.render()
        assert app.robots.where(("blue", 1))[0] == pytest.approx(0.4, abs=0.02)

        app.pick.value = "red 1"  # its own log, at the match's time
        app.ui.planner.render()
        assert "action120" in app.ui.planner.content
        app.beliefs.render()
        assert app.beliefs.team_ball.visible, "the picked robot's team ball, from its log"
        assert tuple(app.beliefs.team_ball.position[:2]) == pytest.approx(TEAM_BALL_RECORDED)
        controls.seek_event(1)  # the penalty, at 7 s: the robot's log follows
        app.board.render()
        assert "player pushing" in app.board.content
        app.ui.planner.render()
        assert "action210" in app.ui.planner.content
        app.match_replay.step(1)
        assert app.match_replay.time == pytest.approx(211 / 30.0, abs=1e-3)

        app.pick.value = "blue 1"  # no log: a warning naming the file, the rest replays
        assert "players/blue-1/*.mcap is missing" in app.status_line.content
        controls.seek_event(0)
        app.board.render()
        assert "<b>1 : 0</b>" in app.board.content and "player pushing" not in app.board.content


def test_a_missing_world_log_is_refused_naming_it(tmp_path):
    with pytest.raises(LogError, match="world.mcap"):
        MatchStationApp(None, port=0, replay=tmp_path)
