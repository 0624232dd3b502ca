"""The match's GameController: the 2006 game's course, penalties and budget, and its packets over real UDP."""

from __future__ import annotations

import socket
import time

import pytest

from player.communication import Communication
from protocol.gamecontroller import (
    NO_TEAM,
    PENALTIES,
    ReturnPacket,
    pack_return,
    unpack_control,
)
from station.match import rules
from station.match.game_controller import EventKind, GameController, GameSettings
from station.match.gc_link import GameControllerLink
from station.match.rules import Call

SHORT = GameSettings(half=60.0, ready_time=10.0, set_time=2.0, penalty_time=30.0)


def playing(settings: GameSettings = SHORT) -> GameController:
    """A game just kicked off at t = 12 s (READY 10 s, SET 2 s)."""
    gc = GameController(settings)
    gc.start(0.0)
    gc.update(settings.ready_time)
    gc.update(settings.ready_time + settings.set_time)
    assert gc.state == "PLAYING"
    return gc


def test_a_game_runs_ready_set_playing_two_halves_and_finishes() -> None:
    gc = GameController(SHORT)
    assert gc.state == "INITIAL"
    gc.start(0.0)
    assert (gc.state, gc.kicking) == ("READY", "red")
    assert gc.packet().secondary_time == 10
    gc.update(9.9)
    assert gc.state == "READY"
    gc.update(10.0)
    assert gc.state == "SET"
    gc.update(12.0)
    assert gc.state == "PLAYING" and gc.kick_off_time == 12.0
    gc.update(40.0)
    assert gc.packet().secs_remaining == 32  # the clock ran in PLAYING only: 60 - 28
    gc.update(72.0)  # the half's 60 s of PLAYING are over
    assert (gc.state, gc.first_half, gc.kicking) == ("READY", False, "blue")
    assert gc.packet().secs_remaining == 60 and gc.packet().first_half == 0
    gc.update(82.0)
    gc.update(84.0)
    assert gc.state == "PLAYING"
    gc.update(144.0)
    assert gc.state == "FINISHED"
    assert gc.packet().kicking_team == NO_TEAM
    kinds = [e.kind for e in gc.events]
    assert (kinds.count(EventKind.HALF_TIME), kinds.count(EventKind.FULL_TIME)) == (1, 1)


def test_the_referee_ends_ready_when_every_robot_is_in_place() -> None:
    gc = GameController(SHORT)
    gc.start(0.0)
    gc.all_in_place(3.0)
    assert gc.state == "SET"
    gc.update(5.0)
    assert gc.state == "PLAYING"


def test_a_goal_scores_and_the_other_team_kicks_off() -> None:
    gc = playing()
    assert gc.goal("red", 20.0, "the ball crossed the yellow goal line")
    assert (gc.score("red"), gc.score("blue")) == (1, 0)
    assert (gc.state, gc.kicking) == ("READY", "blue")
    assert gc.score_text() == "red 1 : 0 blue"
    packet = gc.packet()
    assert packet.kicking_team == SHORT.blue_team
    assert packet.teams[0].score == 1 and packet.teams[0].team_number == SHORT.red_team
    # Out of PLAYING a goal is not given, and says so.
    assert not gc.goal("blue", 21.0, "a roll in READY")
    assert gc.score("blue") == 0 and gc.events[-1].kind == "goal_refused"


def test_a_penalty_is_in_the_packet_counts_down_and_releases() -> None:
    gc = playing()
    gc.penalise("blue", 3, Call.ILLEGAL_DEFENDER, 20.0, "both front paws in its own penalty area")
    robot = gc.packet().teams[1].players[2]
    assert PENALTIES[robot.penalty] == "ILLEGAL_POSITION" and robot.secs_till_unpenalised == 30
    with pytest.raises(ValueError, match="already penalised"):
        gc.penalise("blue", 3, Call.PLAYER_PUSHING, 21.0, "again")
    gc.update(35.0)
    assert gc.packet().teams[1].players[2].secs_till_unpenalised == 15
    events = gc.update(50.0)
    assert [e.kind for e in events] == ["released"] and events[0].number == 3
    assert gc.penalty("blue", 3) is None and gc.packet().teams[1].players[2].penalty == 0


def test_every_2006_call_goes_out_as_a_v18_code() -> None:
    assert {call.code for call in Call} <= set(PENALTIES)
    assert PENALTIES[Call.REQUEST_FOR_PICKUP.code] == "REQUEST_FOR_PICKUP"
    assert PENALTIES[Call.LEAVING_THE_FIELD.code] == "LEAVING_THE_FIELD"


def test_over_the_message_budget_a_team_loses_its_goals() -> None:
    gc = playing()
    budget = rules.message_budget(SHORT.half)
    assert budget == 120  # 1,200 a 10-minute half, pro rata for a 60 s half
    assert rules.message_budget(600.0) == 1200 and rules.message_budget(900.0) == 1500  # 5 extra minutes
    gc.goal("red", 13.0, "test")
    gc.update(30.0)
    gc.update(32.0)
    for _ in range(budget):
        gc.count_message("red", 33.0)
    assert gc.messages_left("red") == 0 and gc.score("red") == 1
    gc.count_message("red", 34.0)
    assert gc.score("red") == 0 and gc.events[-1].kind == "budget"
    assert not gc.goal("red", 35.0, "scored while over budget")
    assert gc.score("red") == 0
    for t in range(36, 200):  # on to half time: a new budget, the goals stay lost
        gc.update(float(t))
        if not gc.first_half:
            break
    assert not gc.first_half and gc.messages_left("red") == budget and gc.score("red") == 0
    gc.all_in_place(gc.events[-1].time)
    gc.update(gc.events[-1].time + SHORT.set_time)
    assert gc.state == "PLAYING" and gc.goal("red", gc.events[-1].time, "a new half, a new budget")
    assert gc.score("red") == 1


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        (dict(red_team=3, blue_team=3), "two different numbers"),
        (dict(players=0), "players 0"),
        (dict(half=float("nan")), "half nan"),
        (dict(first_kick_off="green"), "first_kick_off"),
    ],
)
def test_bad_settings_are_refused_by_name(settings: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        GameSettings(**settings)


def test_bad_calls_are_refused_by_name() -> None:
    gc = playing()
    with pytest.raises(ValueError, match="green"):
        gc.goal("green", 20.0, "no such team")
    with pytest.raises(ValueError, match="player numbers are 1..4"):
        gc.penalise("red", 5, Call.BALL_HOLDING, 20.0, "no such robot")
    with pytest.raises(ValueError, match="not penalised"):
        gc.release("red", 2, 20.0, "never out")
    with pytest.raises(ValueError, match="went back"):
        gc.update(1.0)


def wait_for(condition, timeout: float = 5.0) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def test_a_player_follows_the_game_over_udp_and_its_return_packets_come_back() -> None:
    """The real player Communication hears the link's packets; the link hears its return packets."""
    gc = playing()
    with GameControllerLink(host="127.0.0.1", port=0, return_port=0, interval=0.1) as link:
        player = Communication(SHORT.blue_team, 2, gc_port=0, gc_return_port=link.return_port, return_interval=0.1)
        with player:
            link.port = player.gc_port  # unicast to this one player (a match broadcasts)
            link.set_packet(gc.packet())
            wait_for(lambda: player.game_state().state == "PLAYING")
            gc.penalise("blue", 2, Call.BALL_HOLDING, 20.0, "held 3.4 s")
            link.set_packet(gc.packet())
            wait_for(lambda: player.game_state().penalty == "ILLEGAL_BALL_CONTACT")
            player.set_report(fallen=False, x=1.0, y=-0.5, theta=0.25, ball_age=0.5, ball_x=0.3, ball_y=0.1)
            wait_for(lambda: (SHORT.blue_team, 2) in link.returns())
            heard = link.returns()[(SHORT.blue_team, 2)].packet
            assert (heard.x, heard.y) == pytest.approx((1.0, -0.5), abs=1e-6)
            assert player.game_state().packets_received >= 2 and player.game_state().packets_rejected == 0


def test_the_link_numbers_its_packets_and_bursts_after_a_change() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as ear:
        ear.bind(("127.0.0.1", 0))
        ear.settimeout(2.0)
        gc = GameController(SHORT)
        with GameControllerLink(host="127.0.0.1", port=ear.getsockname()[1], return_port=0, interval=5.0) as link:
            link.set_packet(gc.packet())
            first = [unpack_control(ear.recv(1024)) for _ in range(3)]  # the burst, long before the 5 s tick
            assert [p.packet_number for p in first] == [0, 1, 2]
            gc.start(0.0)
            link.set_packet(gc.packet())
            assert unpack_control(ear.recv(1024)).state == 1  # READY, at once


def test_junk_return_packets_are_counted_not_raised() -> None:
    with GameControllerLink(host="127.0.0.1", port=9, return_port=0, interval=5.0) as link:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as robot:
            target = ("127.0.0.1", link.return_port)
            robot.sendto(b"RGrt junk", target)
            robot.sendto(b"x" * 4000, target)
            bad = bytearray(pack_return(ReturnPacket(1, 1)))
            bad[7] = 7  # fallen must be 0 or 1
            robot.sendto(bytes(bad), target)
            robot.sendto(pack_return(ReturnPacket(3, 1, x=0.5)), target)
            wait_for(lambda: (1, 3) in link.returns())
            assert link.refused == {"length": 2, "content": 1}
            assert list(link.returns()) == [(1, 3)]
