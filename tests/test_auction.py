"""Roles by auction (player/planner/roles/auction.py): the assignment itself, then whole teams of planners talking
over real UDP on loopback (tests/team_squad.py) and real Cores on simulated robots, each in its own world."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager

from player.__main__ import CoreOptions, build_core
from player.communication import Communication
from player.core import Core
from player.planner.planner import MultiLayerPlanner
from player.planner.roles.auction import ATTACKER, DEFENDER, SUPPORTER, Bid, assign
from protocol.teammessage import TeamMessage
from sim.body import SimBody
from sim.config import SimConfig
from tests.team_squad import PARAMS, TEAM, Squad, free_udp_port

MARGIN = PARAMS.auction_margin  # m
#: A team of four in our half, the ball ahead of player 3 (our field frame).
POSES = {1: (-2.4, 0.0, 0.0), 2: (-1.5, 1.0, 0.0), 3: (0.5, -0.3, 0.0), 4: (-0.5, 0.8, 0.0)}
BALL = (0.9, -0.2)


def changes(frames: list[dict[int, str]], number: int) -> int:
    """How often player `number`'s role changed over `frames`."""
    roles = [f[number] for f in frames]
    return sum(a != b for a, b in zip(roles, roles[1:]))


# --- the assignment -------------------------------------------------------------------------------------


def test_the_cheapest_attacks_the_one_gaining_most_by_defending_defends_and_the_rest_support() -> None:
    bids = [Bid(2, 3.0, 1.0, 2.0), Bid(3, 1.0, 1.5, 1.0), Bid(4, 2.0, 2.0, 0.5), Bid(5, 4.0, 3.0, 3.0)]
    assert assign(bids, MARGIN) == {3: ATTACKER, 2: DEFENDER, 4: SUPPORTER, 5: SUPPORTER}
    assert assign(list(reversed(bids)), MARGIN) == assign(bids, MARGIN)  # the order heard makes no difference


def test_a_tie_goes_to_the_lower_number_and_a_holder_keeps_its_role_within_the_margin() -> None:
    assert assign([Bid(4, 1.0, 1.0, 1.0), Bid(3, 1.0, 1.0, 1.0)], MARGIN)[3] == ATTACKER
    holder, challenger = Bid(4, 1.2, 1.0, 1.0, holds=ATTACKER), Bid(3, 1.2 - 0.9 * MARGIN, 1.0, 1.0)
    assert assign([holder, challenger], MARGIN)[4] == ATTACKER
    assert assign([holder, dataclasses.replace(challenger, attack=1.2 - 1.1 * MARGIN)], MARGIN)[3] == ATTACKER


def test_no_bid_from_a_penalised_player_the_goalie_or_a_message_without_costs() -> None:
    bidding = TeamMessage(TEAM, 3, attack_cost=1.0, defend_cost=2.0, support_cost=3.0, role=ATTACKER)
    assert Bid.of(bidding) == Bid(3, 1.0, 2.0, 3.0, ATTACKER)
    for silent in (
        dataclasses.replace(bidding, penalised=True),
        dataclasses.replace(bidding, number=1),
        TeamMessage(TEAM, 3),
    ):
        assert Bid.of(silent) is None


# --- a team of planners over UDP -----------------------------------------------------------------------


def test_the_players_agree_on_the_roles_from_the_same_messages_and_the_nearest_attacks() -> None:
    with Squad(POSES, BALL) as squad:
        frames = squad.run(2.0)
        roles = frames[-1]
        assert roles == {1: "goalie", 3: ATTACKER, 2: DEFENDER, 4: SUPPORTER}, roles  # 2 attacks by number
        assert all(f == roles for f in frames[1:]), "agreed from the first frame after the first messages"
        # Every player's view: each message it heard claims the role the sender plays.
        for p in squad.players.values():
            claimed = {m.number: m.message.role for m in p.channel.mates(squad.now)}
            assert claimed == {n: r for n, r in roles.items() if n != p.number}


def test_the_ball_rolling_to_another_player_hands_the_attack_over_for_everyone_at_once() -> None:
    with Squad(POSES, BALL) as squad:
        squad.run(1.0)
        for p in squad.players.values():
            p.ball = (-0.7, 0.9)  # near player 4 now (player 2 farther, behind it)
        frames = squad.run(8.0)  # the bids go out as the budget allows: a message each 4.5 s or so, saved up
        assert frames[-1][4] == ATTACKER, frames[-1]
        assert all(sorted(f.values()) == sorted(frames[0].values()) for f in frames), "one of each role at all times"
        assert all(changes(frames, n) <= 2 for n in POSES), "a handover, maybe by way of another role, no more"
        assert all(f == frames[-1] for f in frames[-90:]), "settled"


def near_tie_changes(margin: float) -> int:
    """Role changes of players 3 and 4, about as far from a ball that jitters between them (as noisy estimates do)
    for 5 s, with hysteresis `margin` (m)."""
    poses = {1: (-2.4, 0.0, 0.0), 2: (-1.8, 1.0, 0.0), 3: (0.0, -0.5, 0.0), 4: (0.0, 0.5, 0.0)}
    with Squad(poses, (0.8, 0.0), dataclasses.replace(PARAMS, auction_margin=margin)) as squad:
        squad.run(2.0)  # settled: the roles first claimed all at once are sorted out
        frames = []
        for k in range(150):
            wobble = 0.03 * math.sin(k * 1.3)  # m, a few centimetres each way: the bids cross 20-odd times
            for p in squad.players.values():
                p.ball = (0.8, wobble)
            frames.append(squad.step())
        assert sorted(frames[-1].values()) == ["attacker", "defender", "goalie", "supporter"]
        return changes(frames, 3) + changes(frames, 4)


def test_no_flicker_at_a_near_tie() -> None:
    assert near_tie_changes(MARGIN) == 0
    assert near_tie_changes(0.0) >= 2, "without the margin the roles do flip (so the test can fail)"


def test_roles_fall_back_to_fixed_roles_when_the_mates_go_silent() -> None:
    with Squad(POSES, BALL) as squad:
        assert squad.run(1.0)[-1][3] == ATTACKER
        for n in (1, 2, 4):
            squad.silence(n)
        frames = squad.run(PARAMS.mate_stale + 0.5)
        assert frames[0][3] == ATTACKER, "the mates' messages hold until they are stale"
        assert frames[-1] == {3: PARAMS.role_for(3)} == {3: DEFENDER}, "alone: its role by number"


def test_a_player_whose_own_message_went_stale_plays_what_its_mates_leave() -> None:
    """Player 3 attacks, then its messages are lost: after mate_stale its mates leave it out and share attack and
    defence; it must leave itself out as they do (its stale bid would make a second attacker) and support."""
    with Squad(POSES, BALL) as squad:
        assert squad.run(1.0)[-1][3] == ATTACKER
        squad.mute(3)
        frames = squad.run(PARAMS.mate_stale + 1.0)
        assert frames[0][3] == ATTACKER, "its last message holds for the mates until it is stale"
        assert all(sorted(f.values()) == ["attacker", "defender", "goalie", "supporter"] for f in frames), [
            f for f in frames if sorted(f.values()) != ["attacker", "defender", "goalie", "supporter"]
        ][:3]
        assert frames[-1][3] == SUPPORTER and squad.players[3].channel.own(squad.now) is None


# --- real Cores -------------------------------------------------------------------------------------------


@contextmanager
def team_of_cores(poses: dict[int, tuple[float, float, float]], ball: tuple[float, float]) -> Iterator[list[Core]]:
    """One Core per player (the multi-layer planner, the sensor model's percepts), each on a simulated robot in its
    own world (the same placement in each), sharing a team port on loopback; no GameController: PLAYING."""
    port = free_udp_port()
    with ExitStack() as stack:
        cores = []
        for number, pose in poses.items():
            body = SimBody(SimConfig(seed=number, camera=False, start_pose=pose, ball=ball))
            stack.callback(body.close)
            comm = Communication(
                TEAM, number, gc_port=0, team_port=port, default_state="PLAYING", clock=lambda body=body: body.time
            )
            core = build_core(body, CoreOptions(sim_percepts=True), communication=comm, planner=MultiLayerPlanner())
            comm.start()
            stack.callback(comm.stop)
            cores.append(core)
        yield cores


def test_real_cores_give_the_attack_to_the_player_nearest_the_ball() -> None:
    poses = {1: (-2.4, 0.0, 0.0), 2: (-1.6, 0.8, 0.0), 3: (0.4, -0.4, 0.0)}
    with team_of_cores(poses, (1.0, -0.3)) as cores:
        for _ in range(150):  # 5 s
            for core in cores:
                core.step()
        roles = {c.communication.number: c.planner.role.name for c in cores}  # type: ignore[union-attr]
        assert roles == {1: "goalie", 2: DEFENDER, 3: ATTACKER}, roles  # by number 2 would attack
        for core in cores:
            assert core.team is not None and core.team.sent["first"] == 1
            heard = {m.number for m in core.team.mates(core.frame.time)}  # type: ignore[union-attr]
            assert heard == set(poses) - {core.communication.number}  # type: ignore[union-attr]


def test_a_fixed_team_sends_nothing_and_plays_by_number() -> None:
    """The ablation: roles by number, no messages (cerberus-player --team-comm off)."""
    body = SimBody(SimConfig(seed=1, camera=False, start_pose=(0.4, -0.4, 0.0), ball=(1.0, -0.3)))
    comm = Communication(
        TEAM, 3, gc_port=0, team_port=free_udp_port(), default_state="PLAYING", clock=lambda: body.time
    )
    try:
        core = build_core(
            body, CoreOptions(sim_percepts=True, team_comm=False), communication=comm, planner=MultiLayerPlanner()
        )
        comm.start()
        for _ in range(30):
            core.step()
        assert core.team is None and comm.counters.team_out == 0
        assert core.planner.role is not None and core.planner.role.name == DEFENDER  # type: ignore[attr-defined]
    finally:
        comm.stop()
        body.close()
