"""Passing in games (issue 17) when things go wrong, in squads of real planners talking over UDP (tests/team_squad.py):
a penalised passer no longer tells its pass (nor is believed), an intent that never ends (a peer forging it) holds
the mate it names neither in one receive after another nor for longer than a pass can take, and a mate's return
pass right after our own kick is received; and the player's `--passing off` (the match's cerberus-nopass team)
turns passing off over planner.toml's `passing = true`."""

from __future__ import annotations

import dataclasses

from player.__main__ import make_planner, parse_args
from player.communication import Communication
from player.planner.actions.receive_pass import RECEIVE_TIME
from player.planner.params import PlannerParams
from player.planner.pass_play import INTENT_LIMIT
from player.planner.passing import PassChoice
from player.planner.planner import MultiLayerPlanner
from protocol.teammessage import TeamMessage
from station.match.runner import TEAM_KINDS
from tests.team_squad import FRAME, PARAMS, TEAM, Squad
from tests.test_passing_game import BALL, PASSER, RECEIVER
from tests.waiting import wait_for

TO_RECEIVER = PassChoice(3, (0.9, 1.1), 0.9, 0.0, 1.5)  # player 2's pass to player 3, at 3's feet
ON_ITS_WAY = (0.5, 0.6)  # m: where both see the ball after 2's kick


def action(squad: Squad, number: int) -> str:
    """The action player `number` played in the last frame."""
    role = squad.players[number].planner.role
    assert role is not None and role.action is not None
    return role.action.name


def test_a_penalised_passer_tells_no_pass_and_its_receiver_plays_on() -> None:
    """Player 2 decides a pass to 3 and is penalised before its kick: its heartbeats must not keep telling the pass
    (its claim is no longer made in PLAYING), nor 3 believe a penalised mate: 3 stops receiving at once, not after
    the 40 s of the penalty."""
    with Squad({2: PASSER, 3: RECEIVER}, BALL) as squad:
        squad.run(0.5)
        squad.players[2].planner.passing.decided(TO_RECEIVER)
        squad.run(0.7)
        assert action(squad, 3) == "receive_pass", "the pass told is received"
        squad.players[2].penalty = "PLAYER_PUSHING"
        squad.run(1.0)
        claim = squad.players[2].planner.claim
        assert claim is not None and claim.pass_to == 0, f"a penalised robot tells no pass: {claim}"
        told = squad.players[3].channel.mates(squad.now)
        assert [m.message.penalised for m in told] == [True], "3 hears 2 as penalised"
        assert squad.players[3].planner.passing.heard is None
        assert action(squad, 3) != "receive_pass", "the receiver plays on"


def test_an_intent_that_never_ends_holds_the_mate_it_names_neither_again_nor_for_ever() -> None:
    """A peer on the team port keeps telling a pass to player 3 (as an attacker, or a stuck passer, would): 3
    receives once, up to receive_pass's time limit, does not go back to receiving for that same intent, and once
    the intent has been told for INTENT_LIMIT s it is refused (pass_overlong) and 3 hears no pass at all."""
    with Squad({3: RECEIVER}, BALL) as squad:
        port = squad.players[3].communication.team_port
        peer = Communication(TEAM, 2, gc_port=0, team_port=port, clock=lambda: squad.now)
        forged = TeamMessage(TEAM, 2, 0.0, 0.0, 0.0, 0.9, role="attacker", pass_to=3, pass_x=0.9, pass_y=1.1)
        comm = squad.players[3].communication
        peer.start()
        try:
            actions = []
            for frame in range(round((INTENT_LIMIT + 3.0) / FRAME)):
                if frame % 15 == 0:  # twice a second, as a heartbeat cannot be
                    before = comm.counters.team_in
                    peer.send_team_message(forged)
                    wait_for(lambda before=before: comm.counters.team_in > before, what="the peer's message")
                squad.step()
                actions.append(action(squad, 3))
        finally:
            peer.stop()
    receiving = [i * FRAME for i, a in enumerate(actions) if a == "receive_pass"]
    assert receiving, "the intent is received once"
    assert receiving[-1] - receiving[0] <= RECEIVE_TIME + 2 * FRAME, "one receive, not one after another"
    assert len(receiving) >= round((RECEIVE_TIME - 1.0) / FRAME), "and it is not cut short"
    channel = squad.players[3].channel
    assert channel.refused["pass_overlong"] == 1, channel.refused
    assert squad.players[3].planner.passing.heard is None, "the intent told too long is no pass"


def test_a_return_pass_right_after_our_kick_is_received() -> None:
    """Player 2 passes to 3; within PASS_TOLD of 2's kick, 3 passes back: 2 hears it and receives it (it does not
    stay the supporter its own pass made it). 3 supports by number, as the auction has two field players do: a
    change from defending would spend one of the burst of messages 3's pass back needs."""
    with Squad({2: PASSER, 3: RECEIVER}, BALL, dataclasses.replace(PARAMS, role_3="supporter")) as squad:
        squad.run(0.5)
        passer, receiver = squad.players[2].planner, squad.players[3].planner
        passer.passing.decided(TO_RECEIVER)
        squad.run(0.7)
        passer.passing.kicked()
        squad.players[2].ball = squad.players[3].ball = ON_ITS_WAY
        squad.run(0.5)
        receiver.passing.decided(PassChoice(2, PASSER[:2], -2.2, 0.0, 1.5))  # 3's pass back, 1.2 s after the kick
        squad.run(0.7)
        heard = passer.passing.heard
        assert heard is not None and heard.number == 3, "the return pass is heard"
        assert squad.players[2].role == "attacker" and action(squad, 2) == "receive_pass"
        claim = passer.claim
        assert claim is not None and claim.pass_to == 0, "2 tells its own pass no more"


def test_passing_off_on_the_command_line_overrides_planner_toml() -> None:
    """The player's command line as the match's cerberus-nopass team gets it (runner.py's TEAM_KINDS) turns off
    the passing planner.toml turns on; `--passing on` and no option leave it on."""
    assert PlannerParams.load().passing, "planner.toml passes"
    for options, enabled in ((TEAM_KINDS["cerberus-nopass"], False), (("--passing", "on"), True), ((), True)):
        planner = make_planner(parse_args(["--sim", *options]))
        assert isinstance(planner, MultiLayerPlanner)
        assert planner.passing.enabled is enabled, options
