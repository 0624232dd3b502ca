"""player/team.py: the pacing of team messages within the budget over a whole game (real UDP on loopback, a
stand-in GameController sending real control packets), the mates' states, the team ball, and our ends by colour
and half (real Communication and a real Core on a simulated robot)."""

from __future__ import annotations

import dataclasses
import math
import random
import socket
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

import pytest

from player.communication import LOOPBACK_BROADCAST, Communication
from player.core import Core
from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.team_view import Claim, MateState, team_ball
from player.planner.world_model import BallMemory, WorldModel
from player.team import Pacer, TeamChannel, TeamNews, defended_goal, faults
from protocol import field
from protocol.gamecontroller import ControlPacket, TeamInfo, pack_control
from protocol.messages import Environment, EnvironmentObject, GameState, PoseEstimate
from protocol.teammessage import MAX_SIZE, TeamMessage, pack_team_message, unpack_team_message
from sim.arena import ArenaConfig
from sim.body import SimBody
from sim.config import SimConfig
from sim.server import WorldOptions
from station.player_process import PlayerProcess
from tests.rigs import private_gc
from tests.team_squad import PARAMS, TEAM, Squad, free_udp_port, sees
from tests.waiting import wait_for
from tests.world_rig import RunningWorld

OTHER = 9  # the other team's number
BLUE, RED = 0, 1  # GameController colour codes
HALF = 600  # s
BUDGET = 1200  # messages a team per game (RULES-2006.md)


def control(*, budget: int = BUDGET, colour: int = RED, first_half: bool = True, secs: int = HALF) -> bytes:
    """A PLAYING control packet for our team (and the other)."""
    ours = TeamInfo(team_number=TEAM, field_player_colour=colour, message_budget=budget)
    theirs = TeamInfo(team_number=OTHER, field_player_colour=1 - colour, message_budget=BUDGET)
    return pack_control(ControlPacket(state=3, first_half=int(first_half), secs_remaining=secs, teams=(ours, theirs)))


def deliver(sender: socket.socket, data: bytes, comms: list[Communication]) -> None:
    """Send control packet `data` to every player and wait until each has taken it."""
    before = [c.counters.accepted for c in comms]
    for c in comms:
        sender.sendto(data, ("127.0.0.1", c.gc_port))
    for c, n in zip(comms, before):
        wait_for(lambda c=c, n=n: c.counters.accepted > n, what=f"player {c.number}'s control packet")


# --- ends and colours ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "colour, first_half, defend, expected",
    [
        ("red", True, field.SKYBLUE, field.YELLOW),  # the red team defends the yellow goal, whatever --defend says
        ("red", False, field.YELLOW, field.SKYBLUE),  # ... and the other one after half time
        ("blue", True, field.YELLOW, field.SKYBLUE),
        ("blue", False, field.YELLOW, field.YELLOW),
        ("", True, field.SKYBLUE, field.SKYBLUE),  # no packet yet: --defend
        ("", False, field.SKYBLUE, field.YELLOW),
        ("yellow", True, field.SKYBLUE, field.SKYBLUE),  # a colour the 2006 rules do not know: --defend
    ],
)
def test_colour_and_half_give_the_defended_goal(colour: str, first_half: bool, defend: str, expected: str) -> None:
    assert defended_goal(GameState("PLAYING", first_half=first_half, colour=colour), defend) == expected


def test_the_gamecontrollers_colour_turns_a_core_round() -> None:
    """A Core started with --defend yellow, on a simulated robot, hears it plays in blue, then half time."""
    body = SimBody(SimConfig(seed=1, camera=False))
    comm = Communication(TEAM, 2, gc_port=0, team_port=free_udp_port(), clock=lambda: body.time)
    try:
        core = Core(body, communication=comm, defend=field.YELLOW)
        comm.start()
        core.step()
        assert core.landmarks.defending == field.YELLOW  # no packet yet
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gc:
            for colour, first_half, expected in [
                (BLUE, True, field.SKYBLUE),
                (BLUE, False, field.YELLOW),
                (RED, False, field.SKYBLUE),
                (RED, True, field.YELLOW),
            ]:
                deliver(gc, control(colour=colour, first_half=first_half), [comm])
                core.step()
                assert comm.game_state().colour == ("blue" if colour == BLUE else "red")
                assert core.landmarks.defending == expected
                assert core.localization.estimate.defending == expected  # the localizer works in that frame
    finally:
        comm.stop()
        body.close()


# --- pacing within the budget --------------------------------------------------------------------------


@contextmanager
def team_channels(
    numbers: range, state: str = "INITIAL", params: PlannerParams = PARAMS
) -> Iterator[tuple[list[Communication], list[TeamChannel], list[float]]]:
    """Started Communications (real UDP, one team port; `state` until a packet) and their TeamChannels (`params`),
    timed by a shared simulated clock (`clock[0]`, s)."""
    clock = [0.0]
    port = free_udp_port()
    with ExitStack() as stack:
        comms = [
            Communication(TEAM, n, gc_port=0, team_port=port, default_state=state, clock=lambda: clock[0])
            for n in numbers
        ]
        for c in comms:
            c.start()
            stack.callback(c.stop)
        yield comms, [TeamChannel(c, params) for c in comms], clock


@pytest.mark.parametrize("refill", ["game", "half"])
def test_pacing_keeps_a_team_of_four_within_its_budget_over_a_game(refill: str) -> None:
    """Two halves of 600 s; every player has news all the time (its pose jumps 0.5 m each frame: the worst case).
    A stand-in GameController hears the team port (as GameController3 counts), and its packets, once a second,
    tell the budget left: of the game (`game`, GameController3's), or of the half, half as many refilled at half
    time (`half`, ours in station/match); the players pace themselves by it."""
    rng = random.Random(5)
    step = 0.1  # s between two frames of each player (the Core's are 1/30 s: fewer here, the same pacing)
    per_half = refill == "half"
    allowed = BUDGET // 2 if per_half else BUDGET  # messages the GameController's budget starts each count with
    params = dataclasses.replace(PARAMS, budget_refill=refill)
    with team_channels(range(1, 5), params=params) as (comms, channels, clock):
        heard: list[int] = []  # bytes of every team message the GameController heard
        by_half = [0, 0]
        with ExitStack() as stack:
            gc = stack.enter_context(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))
            ear = stack.enter_context(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))
            ear.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            ear.bind((LOOPBACK_BROADCAST, comms[0].team_port))
            ear.setblocking(False)

            def listen() -> None:
                while True:
                    try:
                        heard.append(len(ear.recv(65535)))
                    except BlockingIOError:
                        return

            for half, first in enumerate((True, False)):
                listen()
                start = len(heard) if per_half else 0  # the count the budget is refilled from
                for k in range(round(HALF / step)):
                    clock[0] = half * HALF + k * step
                    if k % 10 == 0:  # every second
                        listen()
                        deliver(
                            gc,
                            control(
                                budget=max(0, allowed - (len(heard) - start)), first_half=first, secs=HALF - k // 10
                            ),
                            comms,
                        )
                    before = sum(c.counters.team_out for c in comms)
                    for c, channel in zip(comms, channels):
                        pose = PoseEstimate(clock[0], rng.uniform(-2, 2), rng.uniform(-1.5, 1.5), 0.0, 0.8, "sloc")
                        channel.tell(
                            clock[0], c.game_state(), TeamNews(pose, sees(clock[0], (0, 0, 0), None), False, None)
                        )
                    by_half[half] += sum(c.counters.team_out for c in comms) - before
            wait_for(lambda: (listen(), len(heard))[1] == sum(c.counters.team_out for c in comms), what="all heard")
    total = len(heard)
    sent = {reason for ch in channels for reason in ch.sent}
    print(f"team messages: {total} of {BUDGET} ({by_half[0]} + {by_half[1]}), largest {max(heard)} B")
    assert total <= BUDGET, "within the budget"
    assert total >= 0.85 * BUDGET, "and it spends it: news goes out as often as the budget allows"
    assert by_half[1] >= 0.4 * total, "spread over the game, not spent in the first half"
    if per_half:
        assert all(0.85 * allowed <= n <= allowed for n in by_half), "each half's budget spent, none overrun"
    assert max(heard) <= MAX_SIZE and "moved" in sent and sent <= {"first", "moved", "heartbeat"}


def test_without_a_gamecontroller_a_player_paces_by_the_leagues_budget() -> None:
    """No packet (--state PLAYING): the budget of a game (game_messages over game_length), team_size players."""
    with team_channels(range(2, 3), "PLAYING") as (comms, channels, clock):
        rng = random.Random(1)
        for k in range(3000):  # 300 s of news every frame
            clock[0] = k * 0.1
            pose = PoseEstimate(clock[0], rng.uniform(-2, 2), 0.0, 0.0, 0.8, "sloc")
            channels[0].tell(clock[0], comms[0].game_state(), TeamNews(pose, None, False, None))
    p = PARAMS
    share = (1 - p.budget_reserve) * (p.game_messages - p.team_size) / p.team_size * 300 / p.game_length
    assert share - 1 <= comms[0].counters.team_out <= share + p.send_burst, f"about {share:.0f} messages"


def sends(channel: TeamChannel, comm: Communication, clock: list[float], seconds: float, pose_at) -> list[float]:
    """Frames every 0.1 s for `seconds` s of `clock`, the pose `pose_at(t)` told each frame (no ball); when
    messages went (s)."""
    went = []
    for k in range(round(seconds / 0.1)):
        clock[0] = k * 0.1
        pose = PoseEstimate(clock[0], *pose_at(clock[0]), 0.0, 0.8, "sloc")
        if channel.tell(clock[0], comm.game_state(), TeamNews(pose, None, False, None)) is not None:
            went.append(clock[0])
    return went


def test_a_standing_player_is_heard_before_its_mates_drop_it_as_stale() -> None:
    """A budget that fills a token in 6 s: news spends the bucket (down to the token kept for urgent news), then the
    player stands. Two tokens for a heartbeat
    would take 11 s, beyond mate_stale; the keepalive at mate_stale / 2 takes one."""
    params = dataclasses.replace(PARAMS, game_messages=893)  # (1 - reserve) x 889 / (4 x 1200 s): 1/6 a second
    with team_channels(range(2, 3), "PLAYING") as (comms, _, clock):
        channel = TeamChannel(comms[0], params)
        went = sends(channel, comms[0], clock, 60.0, lambda t: (-1.0 if t > 0.95 or round(t * 10) % 2 == 0 else 1.0, 0))
    assert went[:2] == pytest.approx([0.0, 0.5]) and went[2] > 1.0, "news spent the bucket but the urgent token"
    gaps = [b - a for a, b in zip(went, went[1:])]
    assert max(gaps) < params.mate_stale, gaps
    assert channel.sent["heartbeat"] >= 8


def test_while_the_gamecontroller_is_silent_no_message_goes() -> None:
    """One packet, then silence: the budget the packet told is frozen, so nothing may go after gc_timeout."""
    with team_channels(range(2, 3)) as (comms, channels, clock):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gc:
            deliver(gc, control(), comms)
        went = sends(channels[0], comms[0], clock, 60.0, lambda t: (math.sin(t), 0.0))  # news all the time
    assert comms[0].game_state().state == "PLAYING"
    assert went and max(went) <= comms[0].gc_timeout, went


def test_the_mates_messages_since_the_last_packet_count_against_the_budget() -> None:
    """The packet leaves the team 40 messages; a mate sends 36 of them after it: 4 left, one each on the way, so
    we send nothing (the packet's 40 alone would let us)."""
    with team_channels(range(2, 4)) as (comms, channels, clock):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gc:
            deliver(gc, control(budget=40), comms)
        assert comms[0].budget_left == 40
        for k in range(36):
            comms[1].send_team_message(TeamMessage(TEAM, 3, x=0.01 * k))
        wait_for(lambda: comms[0].counters.team_in == 36, what="the mate's messages")
        assert comms[0].budget_left == 4 and comms[1].budget_left == 4  # heard, or sent
        went = sends(channels[0], comms[0], clock, 3.0, lambda t: (math.sin(t), 0.0))
    assert went == [] and comms[0].counters.team_out == 0


def test_a_player_restarted_late_in_the_first_half_paces_for_a_whole_second_half() -> None:
    """100 s left of the first half when it first hears the GameController: the second half is still to come."""
    pacer = Pacer(dataclasses.replace(PARAMS, budget_refill="game"))
    rate = pacer.rate(GameState("PLAYING", first_half=True, secs_remaining=100), BUDGET)
    expected = (1 - PARAMS.budget_reserve) * (BUDGET - PARAMS.team_size) / (PARAMS.team_size * (100 + HALF))
    assert rate == pytest.approx(expected) and pacer.half_length == PARAMS.game_length / 2 == HALF
    per_half = Pacer(PARAMS).rate(GameState("PLAYING", first_half=True, secs_remaining=100), BUDGET // 2)
    assert PARAMS.budget_refill == "half" and per_half == pytest.approx(
        (1 - PARAMS.budget_reserve) * (BUDGET // 2 - PARAMS.team_size) / (PARAMS.team_size * 100)
    ), "a budget refilled at half time lasts the half left"


def test_a_walk_s_moved_news_always_leaves_a_token_for_a_pass_or_a_role() -> None:
    """The walk makes "moved" news about every second; spent down to the last token, a pass decided at the grab
    waited for a token and was kicked before the mate was told (tests/test_passing_game_world.py failed so)."""
    pacer = Pacer(PARAMS)
    pacer.spend(100.0)
    pacer.tokens = 1.5
    now = 101.0  # after send_min_interval, before the keepalive's silence
    assert not pacer.may_send(now, "moved") and not pacer.may_send(now, "ball"), "one token: kept for urgent news"
    assert all(pacer.may_send(now, reason) for reason in ("pass", "role", "fallen", "penalised"))
    pacer.tokens = 2.0
    assert pacer.may_send(now, "moved"), "two tokens: one may go on a moved pose"
    pacer.spend(now)
    assert pacer.tokens == 1.0 and pacer.may_send(now + PARAMS.send_min_interval, "pass")


def test_nothing_is_sent_outside_playing() -> None:
    with team_channels(range(2, 3)) as (comms, channels, clock):
        for k in range(100):
            clock[0] = k * 0.1
            pose = PoseEstimate(clock[0], k * 0.5, 0.0, 0.0, 0.8, "sloc")
            channels[0].tell(clock[0], comms[0].game_state(), TeamNews(pose, None, False, None))
    assert comms[0].game_state().state == "INITIAL" and comms[0].counters.team_out == 0


# --- the mates and the team ball -----------------------------------------------------------------------


def mate(
    number: int,
    ball: tuple[float, float],
    *,
    age: float = 0.0,
    ball_age: float = 0.0,
    confidence: float = 0.9,
    ball_confidence: float = 0.9,
    penalised: bool = False,
) -> MateState:
    message = TeamMessage(
        TEAM,
        number,
        confidence=confidence,
        ball_x=ball[0],
        ball_y=ball[1],
        ball_age=ball_age,
        ball_confidence=ball_confidence,
        penalised=penalised,
    )
    return MateState(message, age)


def test_the_team_ball_weighs_age_and_confidence_and_leaves_out_a_lost_mate() -> None:
    a, b = mate(2, (1.0, 0.0), ball_age=0.0), mate(3, (1.2, 0.0), age=1.0)  # b's word is a second old
    fused = team_ball((a, b), PARAMS)
    assert fused is not None and fused.mates == 2
    assert fused.x == pytest.approx((1.0 * 1.0 + 1.2 * 0.5) / 1.5) and fused.age == pytest.approx(1.0 / 3)
    lost = mate(4, (-2.0, 1.0), confidence=0.2)  # a mate that does not know where it is sees the ball elsewhere
    assert team_ball((a, b, lost), PARAMS) == fused
    too_old = mate(2, (1.0, 0.0), age=PARAMS.team_ball_age - 1.0, ball_age=1.5)
    off_the_field = mate(3, (1.0, 0.0), penalised=True)
    never_seen = mate(4, (0.0, 0.0), ball_age=-1.0)
    assert team_ball((too_old, off_the_field, never_seen), PARAMS) is None


def test_the_team_ball_stands_in_for_our_lost_ball_but_not_near_us() -> None:
    pose = PoseEstimate(10.0, -1.0, 0.0, 0.0, 0.9, "sloc")
    mates = (mate(3, (1.0, 0.5)),)
    shared = team_ball(mates, PARAMS)

    def world(ball: tuple[float, float] | None, memory: BallMemory, at: PoseEstimate = pose) -> WorldModel:
        inputs = PlannerInputs(
            at.time, GameState("PLAYING"), sees(at.time, (at.x, at.y, at.theta), ball), at, mates=mates
        )
        return WorldModel.build(inputs, memory, PARAMS.ball_lost_time, shared, PARAMS.team_ball_near)

    memory = BallMemory()
    own = world((0.0, 0.0), memory).ball
    assert own is not None and not own.shared and own.field_position == pytest.approx((0.0, 0.0))  # ours first
    later = dataclasses.replace(pose, time=pose.time + PARAMS.ball_lost_time + 0.5)
    told = world(None, memory, later).ball  # ours lost: the mates'
    assert told is not None and told.shared and not told.fresh and told.field_position == (1.0, 0.5)
    assert told.x == pytest.approx(2.0) and told.y == pytest.approx(0.5)
    near = dataclasses.replace(later, x=0.7, y=0.3)
    assert world(None, BallMemory(), near).ball is None, "within team_ball_near our own eyes must find it"


def test_a_player_that_does_not_see_the_ball_walks_to_the_mates_ball() -> None:
    """Player 3, blind to the ball, is nearest to where its mates see it: it attacks and walks there."""
    poses = {2: (-2.0, 1.0, 0.0), 3: (0.0, -0.8, 0.0), 4: (-1.5, -1.0, 0.0)}
    with Squad(poses, (1.2, -0.6)) as squad:
        squad.players[3].ball = None
        squad.run(1.0)
        player = squad.players[3]
        assert player.role == "attacker" and player.planner.state is not None
        assert player.planner.state.action == "go_to_ball", player.planner.state.history
        assert player.request is not None and player.request.forward > 0.05  # on its way, facing the ball
        assert abs(player.planner.head.pan) < 0.6  # and looking where it goes


def test_mates_go_stale_and_a_mates_not_finite_message_is_refused_and_counted() -> None:
    with team_channels(range(2, 3)) as (comms, channels, clock):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as peer:
            peer.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            for msg in (TeamMessage(TEAM, 3, x=math.nan), TeamMessage(TEAM, 4, x=1.0)):
                peer.sendto(pack_team_message(msg), (LOOPBACK_BROADCAST, comms[0].team_port))
            wait_for(lambda: comms[0].counters.team_in == 2, what="two messages")
        channel = channels[0]
        for _ in range(3):
            assert [m.number for m in channel.mates(clock[0])] == [4]  # 3's NaN reaches neither auction nor ball
        assert channel.refused == {"not_finite": 1}, "counted once, not once a frame"
        clock[0] = PARAMS.mate_stale + 0.1
        assert channel.mates(clock[0]) == () == channel.mates(clock[0] + 1.0)
        assert channel.refused == {"not_finite": 1, "stale": 1}, "4 went stale (3's message was counted already)"


def broadcast(comm: Communication, messages: list[TeamMessage]) -> None:
    """`messages` from a peer socket on `comm`'s team port, and wait until `comm` has heard them all."""
    before = comm.counters.team_in
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as peer:
        peer.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        for msg in messages:
            peer.sendto(pack_team_message(msg), (LOOPBACK_BROADCAST, comm.team_port))
        wait_for(lambda: comm.counters.team_in == before + len(messages), what=f"{len(messages)} messages")


def test_a_junk_mate_message_is_refused_and_counted_and_the_good_mates_ball_is_used() -> None:
    """As an attacker would: each junk field alone (numbers 4-10), and all of them at once (11), whose weight would
    outweigh the real mate's ball (-1 x -1 > 0.9 x 0.9)."""
    good = TeamMessage(TEAM, 3, confidence=0.9, ball_x=1.0, ball_age=0.0, ball_confidence=0.9, attack_cost=2.0)
    junk = [
        {"confidence": -1.0},
        {"ball_confidence": 1.5},
        {"ball_x": 40.0, "ball_y": -30.0},
        {"ball_age": -5.0},
        {"x": 40.0},
        {"support_cost": 1e9},  # defend - support would win the defence
        {"y": -PARAMS.mate_field_margin - 2.5},
        {"confidence": -1.0, "ball_confidence": -1.0, "ball_x": 40.0, "ball_y": -30.0},
    ]
    bad = [dataclasses.replace(good, number=4 + k, **fields) for k, fields in enumerate(junk)]
    for message in bad:
        assert set(faults(message, PARAMS).values()) == {"out_of_range"}, message
    assert faults(good, PARAMS) == {}
    with team_channels(range(2, 3)) as (comms, channels, clock):
        broadcast(comms[0], [good, *bad])
        channel = channels[0]
        for _ in range(3):
            mates = channel.mates(clock[0])
            assert [m.number for m in mates] == [3]
        assert channel.refused == {"out_of_range": len(bad)}, "each counted once, not once a frame"
    fused = team_ball(mates, PARAMS)
    assert fused is not None and (fused.x, fused.y, fused.mates) == (1.0, 0.0, 1)


def test_our_own_junk_ball_goes_out_as_no_ball_and_the_mates_believe_the_rest() -> None:
    """My Environment's ball with a NaN age (max(0, nan) is 0: it would go out as seen now) or a NaN confidence
    (the mates would refuse the whole message): sent as never seen, counted."""
    with team_channels(range(2, 4), "PLAYING") as (comms, channels, clock):
        pose = PoseEstimate(0.0, 0.5, 0.2, 0.0, 0.8, "sloc")
        ball = EnvironmentObject("ball", "ball", 1.0, 0.0, 0.9, 10, 0.0, (0.0, 0.0))
        for k, junk in enumerate(({"age": math.nan}, {"confidence": math.nan}, {"distance": 50.0})):
            clock[0] = k * 4.0  # a heartbeat each
            environment = Environment(clock[0], k, (dataclasses.replace(ball, **junk),))
            claim = Claim("attacker", 1.0, 2.0, math.inf) if k == 2 else None  # an infinite bid too
            assert channels[0].tell(clock[0], comms[0].game_state(), TeamNews(pose, environment, False, claim))
            wait_for(lambda k=k: comms[1].counters.team_in == k + 1, what="our message")
            heard = comms[1].team_mates()[2][1]
            assert (heard.ball_age, heard.ball_confidence, heard.x) == (-1.0, 0.0, 0.5), heard
            assert faults(heard, PARAMS) == {} and [m.number for m in channels[1].mates(clock[0])] == [2]
        assert heard.attack_cost == heard.support_cost == -1.0, "no bid rather than junk"
        assert channels[0].cleaned == {"ball": 3, "bids": 1} and channels[1].refused == {}


def test_after_a_goal_the_bids_from_before_the_kick_off_are_left_out_ours_too() -> None:
    with team_channels(range(2, 4), "PLAYING") as (comms, channels, clock):
        pose = PoseEstimate(0.0, 0.5, 0.2, 0.0, 0.8, "sloc")
        for c in channels:
            assert c.tell(0.0, comms[0].game_state(), TeamNews(pose, None, False, Claim("attacker", 1.0, 1.0, 1.0)))
        wait_for(lambda: all(c.counters.team_in == 1 for c in comms), what="the messages")
        channel = channels[0]
        assert [m.number for m in channel.mates(0.1, field.YELLOW, GameState("PLAYING"))] == [3] and channel.own(0.1)
        for t, state in ((1.0, "READY"), (2.0, "SET")):  # a goal; READY and SET shorter than mate_stale
            assert [m.number for m in channel.mates(t, field.YELLOW, GameState(state))] == [3]
        clock[0] = 2.495  # the mate heard the kick-off (at 2.48) and spoke before our frame (at 2.5) saw it
        comms[1].send_team_message(TeamMessage(TEAM, 3, x=-0.5, attack_cost=1.0, defend_cost=1.0, support_cost=1.0))
        wait_for(lambda: comms[0].counters.team_in == 2, what="the mate's word after the kick-off")
        kick_off = GameState("PLAYING", last_packet_age=0.02)  # the packet saying so came 20 ms ago
        assert [m.message.x for m in channel.mates(2.5, field.YELLOW, kick_off)] == [-0.5], "only what came after"
        assert channel.own(2.5) is None, "ours from before the kick-off too"
        assert channel.tell(2.5, comms[0].game_state(), TeamNews(pose, None, False, Claim("attacker", 1.0, 1.0, 1.0)))
        assert channel.sent["again"] == 1 and channel.own(2.6) is not None
        assert channel.refused == {}, "left out, not refused: they were not wrong"


def test_after_the_change_of_ends_a_mates_message_from_the_first_half_is_left_out() -> None:
    with team_channels(range(2, 4)) as (comms, channels, clock):
        comms[1].send_team_message(TeamMessage(TEAM, 3, x=1.0))
        wait_for(lambda: comms[0].counters.team_in == 1, what="a message")
        channel = channels[0]
        assert [m.message.x for m in channel.mates(0.0, field.YELLOW)] == [1.0]
        clock[0] = 0.5
        assert channel.mates(0.5, field.SKYBLUE) == (), "the second half: +x is the other way now"
        comms[1].send_team_message(TeamMessage(TEAM, 3, x=-1.0))
        wait_for(lambda: comms[0].counters.team_in == 2, what="another")
        assert [m.message.x for m in channel.mates(0.6, field.SKYBLUE)] == [-1.0]


def test_two_player_daemons_on_one_world_tell_each_other_and_share_out_the_roles(tmp_path: Path) -> None:
    """Two `cerberus-player --body` processes of one team on a private team port, driving two robots of one world
    (the sensor model's percepts), player 3 near the ball and player 2 far from it: by number 2 would attack and 3
    defend; only by hearing each other do 3 attack and 2 support (alone, each claims its role by number)."""
    placement = tmp_path / "placement.toml"
    placement.write_text("[red.2]\nx = -1.6\ny = 0.8\n[red.3]\nx = 0.2\ny = -0.3\n[ball]\nx = 0.7\ny = -0.2\n")
    config = ArenaConfig(red=3, blue=0, camera=False, placement=placement)
    port = free_udp_port()
    latest: dict[int, TeamMessage] = {}
    expected = {2: "supporter", 3: "attacker"}  # two field players: no defender (player/planner/roles/auction.py)
    with ExitStack() as stack:
        world = stack.enter_context(RunningWorld(config, WorldOptions(percepts="model", red_team=TEAM, wait_players=2)))
        ear = stack.enter_context(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))
        ear.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        ear.bind((LOOPBACK_BROADCAST, port))
        ear.settimeout(0.5)
        for number in (2, 3):
            body = ["--body", f"tcp://127.0.0.1:{world.server.port}", "--team", str(TEAM), "--number", str(number)]
            extra = [*private_gc(), "--state", "PLAYING", "--team-port", str(port)]  # our --team-port last
            player = PlayerProcess(0, realtime=False, quiet=True, body=body, extra=extra)
            stack.enter_context(player)
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and {n: m.role for n, m in latest.items()} != expected:
            try:
                message = unpack_team_message(ear.recv(65535))
            except TimeoutError:
                continue
            latest[message.number] = message
    assert {n: m.role for n, m in latest.items()} == expected, latest
    assert all(m.team == TEAM and m.attack_cost >= 0 for m in latest.values())


def test_a_message_that_cannot_go_is_counted_not_raised() -> None:
    """Our own message too long for 128 bytes, or no running Communication: the Core's frame goes on."""
    comm = Communication(TEAM, 2, gc_port=0, team_port=free_udp_port(), default_state="PLAYING")
    channel = TeamChannel(comm, PARAMS)
    assert channel.tell(0.0, comm.game_state(), TeamNews(None, None, False, Claim("attacker"))) is None  # not started
    with comm:
        assert channel.tell(1.0, comm.game_state(), TeamNews(None, None, False, Claim("x" * 200))) is None
    assert channel.refused == {"not_running": 1, "not_encodable": 1} and channel.told is None
