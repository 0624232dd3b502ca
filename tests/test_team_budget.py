"""Issue 15: a team never goes over its team-message budget, whatever happens (player/team.py's Pacer,
player/communication.py's budget_left). Real UDP on loopback: four players' Communications and TeamChannels, and a
stand-in GameController that hears the team port and counts, as the match's officials do, at its own frames, while
its control packets go out every 0.5 s (station/match/gc_link.py) with the count of its last frame."""

from __future__ import annotations

import dataclasses
import math
import socket
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from player.communication import LOOPBACK_BROADCAST, Communication
from player.planner.team_view import Claim
from player.team import TeamChannel, TeamNews
from protocol.gamecontroller import ControlPacket, TeamInfo, pack_control
from protocol.messages import PoseEstimate
from protocol.teammessage import TeamMessage
from station.match.message_tally import MessageTally
from tests.team_squad import PARAMS, TEAM
from tests.test_team import OTHER, deliver, team_channels
from tests.waiting import wait_for

STEP = 0.1  # s between two frames of each player (the Core's are 1/30 s: fewer here, the same pacing)
PACKET_EVERY = 5  # frames: a control packet every 0.5 s, as gc_link sends them
ROLES = ("attacker", "defender", "supporter")


class StandInGameController:
    """Hears the team port like station/match/runner.py's TeamEar and counts what it heard at its frames
    (`frame`); its packets tell the budget left as of its last frame, as the match's do."""

    def __init__(self, team_port: int, budget: int) -> None:
        self.budget = budget
        self.heard = 0  # team messages on the port so far
        self.counted = 0  # ... counted at the last frame
        self.ear = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.ear.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.ear.bind((LOOPBACK_BROADCAST, team_port))
        self.ear.setblocking(False)
        self.sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def listen(self) -> None:
        """Take in every message on the port so far."""
        while True:
            try:
                self.ear.recv(65535)
            except BlockingIOError:
                return
            self.heard += 1

    def frame(self) -> None:
        """The officials' frame: what was heard is counted."""
        self.listen()
        self.counted = self.heard

    def send(self, comms: list[Communication], secs: int, first_half: bool = True) -> None:
        """A PLAYING packet with the budget left as of the last frame, taken by every player."""
        ours = TeamInfo(team_number=TEAM, field_player_colour=1, message_budget=max(0, self.budget - self.counted))
        theirs = TeamInfo(team_number=OTHER, field_player_colour=0, message_budget=self.budget)
        packet = ControlPacket(state=3, first_half=int(first_half), secs_remaining=secs, teams=(ours, theirs))
        deliver(self.sender, pack_control(packet), comms)

    def close(self) -> None:
        self.ear.close()
        self.sender.close()


@contextmanager
def team_and_gc(
    budget: int,
) -> Iterator[tuple[list[Communication], list[TeamChannel], list[float], StandInGameController]]:
    """Four players (numbers 1-4) and a stand-in GameController with `budget` messages for the half."""
    with team_channels(range(1, 5)) as (comms, channels, clock):
        gc = StandInGameController(comms[0].team_port, budget)
        try:
            yield comms, channels, clock, gc
        finally:
            gc.close()


def play_half(
    half: float,
    comms: list[Communication],
    channels: list[TeamChannel],
    clock: list[float],
    gc: StandInGameController,
    claim: Callable[[int, int], Claim | None],
    busy: Callable[[float], bool] = lambda _t: False,
) -> list[list[float]]:
    """A half of `half` s: every frame each player has news (its pose jumps), and claims `claim(frame, number)`;
    the GameController counts at every frame unless `busy(t)` (its officials are carrying robots: the packets
    go on with the old count). When each player's messages went (s)."""
    went: list[list[float]] = [[] for _ in comms]
    for k in range(round(half / STEP)):
        clock[0] = t = k * STEP
        if not busy(t):
            gc.frame()
        if k % PACKET_EVERY == 0:
            gc.send(comms, secs=math.ceil(half - t))
        for i, (c, channel) in enumerate(zip(comms, channels)):
            pose = PoseEstimate(t, 2.0 * math.sin(k + i), 1.5 * math.cos(k), 0.0, 0.8, "sloc")
            if channel.tell(t, c.game_state(), TeamNews(pose, None, False, claim(k, c.number))) is not None:
                went[i].append(t)
    sent = sum(c.counters.team_out for c in comms)
    wait_for(lambda: (gc.listen(), gc.heard)[1] == sent, what="every message heard by the GameController")
    return went


def test_packets_repeated_while_the_officials_are_busy_do_not_give_back_the_messages_sent_since() -> None:
    """The last 8 s of a 30 s half, the officials are busy (a carry: their frames wait on the world) and every
    packet repeats the count of their last frame. A player that took each packet's budget as the truth would get
    back the messages sent since at every packet, and the team, spending the half's end, would overrun the
    budget (72 of 60 with the old reckoning); budget_left only ever goes down within a half."""
    half, budget = 30.0, 60  # s, messages: 2 a second, as the match's pro rata budget
    with team_and_gc(budget) as (comms, channels, clock, gc):
        went = play_half(half, comms, channels, clock, gc, lambda _k, _n: None, busy=lambda t: t >= half - 8.0)
        assert gc.counted < gc.heard, "the officials' count did lag behind"
        assert all(c.budget_left is not None and c.budget_left >= 0 for c in comms), [c.budget_left for c in comms]
    print(f"heard {gc.heard} of {budget}, counted {gc.counted} at the officials' last frame")
    assert gc.heard <= budget, "never over the budget"
    assert gc.heard >= 0.8 * budget, "and the budget is spent: the pacing is not starved"
    assert all(max(b - a for a, b in zip(w, w[1:])) < channels[0].params.mate_stale for w in went), "none stale"


def test_a_flood_of_role_changes_and_pass_intents_cannot_overdraw_the_budget() -> None:
    """Every player changes its role and its pass intent every frame (a flapping auction, an attacker's worst):
    each is news, and none may go without a token; the budget holds and the mates still hear every player well
    within mate_stale."""
    half, budget = 20.0, 40

    def flapping(k: int, number: int) -> Claim:
        return Claim(ROLES[(k + number) % 3], pass_to=(k + number) % 5, pass_x=0.5, pass_y=0.0)

    with team_and_gc(budget) as (comms, channels, clock, gc):
        went = play_half(half, comms, channels, clock, gc, flapping)
    reasons = sum((channel.sent for channel in channels), start=type(channels[0].sent)())
    print(f"heard {gc.heard} of {budget}: {dict(reasons)}")
    assert gc.heard <= budget
    assert reasons["role"] + reasons["pass"] > 0.5 * gc.heard, "the news was the flood's"
    assert all(w and w[0] == 0.0 for w in went), "each player's first message went at once"
    assert all(max(b - a for a, b in zip(w, w[1:])) < channels[0].params.mate_stale for w in went), "none stale"


def test_junk_on_our_team_port_counts_against_the_budget_as_the_gamecontroller_counts_it() -> None:
    """The GameController counts every message on the team port: so does budget_left, junk and namesakes too
    (not our own echo: that is our message, counted once as sent)."""
    with team_channels(range(2, 4)) as (comms, _, _clock):
        gc = StandInGameController(comms[0].team_port, 40)
        try:
            gc.send(comms, secs=60)
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as attacker:
                attacker.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
                for _ in range(10):
                    attacker.sendto(b"not a team message", (LOOPBACK_BROADCAST, comms[0].team_port))
            wait_for(lambda: comms[0].budget_left == comms[1].budget_left == 30, what="the junk counted")
            comms[0].send_team_message(message_of(comms[0]))
            wait_for(lambda: comms[1].counters.team_in == 1, what="the mate heard us")
            wait_for(lambda: sum(comms[0].counters.rejected.values()) == 11, what="our echo and the junk")
            assert comms[0].budget_left == comms[1].budget_left == 29, "our echo is not counted twice"
        finally:
            gc.close()


def message_of(comm: Communication) -> TeamMessage:
    """A team message of `comm`'s player."""
    return TeamMessage(comm.team, comm.number, x=0.1)


def test_a_packet_can_lower_the_budget_left_but_not_raise_it_until_the_next_half() -> None:
    """A packet older than the messages heard since (the officials count at their frame) must not give them back;
    a packet of the second half (refilled) starts the reckoning anew."""
    with team_channels(range(2, 3)) as (comms, _, _clock):
        comm = comms[0]
        gc = StandInGameController(comm.team_port, 40)
        try:
            gc.send(comms, secs=60)
            for _ in range(6):
                comm.send_team_message(message_of(comm))
            assert comm.budget_left == 34
            gc.send(comms, secs=59)  # the officials have not counted them yet: 40 again
            assert comm.budget_left == 34, "not given back"
            wait_for(lambda: (gc.listen(), gc.heard)[1] == 6, what="our messages heard by the GameController")
            gc.frame()
            gc.budget = 30  # a lower word is taken
            gc.send(comms, secs=58)
            assert comm.budget_left == 24
            gc.budget, gc.heard, gc.counted = 240, 0, 0  # half time: a new budget
            gc.send(comms, secs=60, first_half=False)
            assert comm.budget_left == 240 == comm.message_budget
            gc.budget = 250
            gc.send(comms, secs=59, first_half=False)
            assert comm.budget_left == 240 and comm.message_budget == 250, "the same half: not raised"
        finally:
            gc.close()


def test_the_match_summary_tells_who_spent_the_budget_and_why() -> None:
    """station/match/message_tally.py: by half, state, sender and the sender's reason, read off the wire."""
    tally = MessageTally(("red", "blue"), PARAMS)
    first = TeamMessage(TEAM, 2, x=0.0, role="defender")
    for state, message in [
        ("PLAYING", first),
        ("PLAYING", dataclasses.replace(first, x=0.1)),  # no news: a heartbeat
        ("PLAYING", dataclasses.replace(first, x=0.1, role="attacker")),
        ("PLAYING", dataclasses.replace(first, x=0.1, role="attacker", pass_to=3)),
        ("READY", dataclasses.replace(first, x=1.0, role="attacker", pass_to=3)),  # moved 0.9 m
        ("READY", None),  # junk on the port: counted too
        ("PLAYING", TeamMessage(TEAM, 99)),  # a number no player has: not kept
    ]:
        tally.count("red", True, state, message)
    tally.count("red", False, "PLAYING", first)  # the second half: the sender's first again
    red = tally.summary()["red"]
    assert red["first"] == {
        "total": 7,
        "by_state": {"PLAYING": 5, "READY": 2},
        "by_sender": {"2": 5, "undecoded": 2},
        "by_reason": {"first": 1, "heartbeat": 1, "moved": 1, "pass": 1, "role": 1, "undecoded": 2},
    }
    assert red["second"]["by_reason"] == {"first": 1} and tally.summary()["blue"]["first"]["total"] == 0
