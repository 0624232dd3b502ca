"""The team message as issue 15 extends it (protocol/teammessage.py): within 128 bytes at its worst, an original
message still decodes, and what a peer sends that is junk, foreign or too long is refused and counted by a real
Communication on loopback, which goes on hearing its mates."""

from __future__ import annotations

import socket

import msgpack

from player.communication import LOOPBACK_BROADCAST, Communication
from player.planner.factory import ROLES
from player.planner.roles.game_states import Standing
from protocol.teammessage import MAX_SIZE, OLD_FIELDS, TeamMessage, pack_team_message, unpack_team_message
from tests.team_squad import TEAM, free_udp_port
from tests.waiting import wait_for

#: A value each float field holds at its longest (float32, 5 bytes in msgpack: no small integer shortcut).
LONG_FLOAT = -1234.5678  # m, s or 1


def test_the_message_at_its_worst_fits_128_bytes() -> None:
    """Every field at its longest encoding: the largest team and player numbers, every float a float32, every flag
    set (no default left off the end) and the longest role name any planner claims."""
    roles = [*ROLES, "chaser", Standing.name]
    worst = TeamMessage(
        254,
        20,
        *(LONG_FLOAT,) * 7,
        fallen=True,
        role=max(roles, key=len),
        ball_confidence=LONG_FLOAT,
        attack_cost=LONG_FLOAT,
        defend_cost=LONG_FLOAT,
        support_cost=LONG_FLOAT,
        penalised=True,
        pass_to=20,
        pass_x=LONG_FLOAT,
        pass_y=LONG_FLOAT,
    )
    data = pack_team_message(worst)
    assert len(msgpack.unpackb(data[4:])) == 19, "all nineteen fields travel (the pass intent too)"
    assert len(data) <= MAX_SIZE, f"{len(data)} bytes"
    assert len(data) <= 112, f"{len(data)} bytes: room left for a few more fields"
    got = unpack_team_message(data)
    assert (got.role, got.pass_to) == (worst.role, worst.pass_to)


def test_an_original_message_decodes_and_defaults_at_the_end_stay_home() -> None:
    original = (5, 2, 1.5, -0.5, 0.25, 0.75, 2.0, -1.0, 3.5, True, "attacker")  # the eleven fields of issue 5
    got = unpack_team_message(b"CBtm" + msgpack.packb(list(original), use_single_float=True))
    assert got == TeamMessage(*original) and got.attack_cost < 0 and not got.penalised
    assert len(msgpack.unpackb(pack_team_message(TeamMessage(5, 2))[4:])) == OLD_FIELDS
    assert len(msgpack.unpackb(pack_team_message(TeamMessage(5, 2, attack_cost=1.0))[4:])) == OLD_FIELDS + 2


def test_junk_foreign_and_oversized_team_messages_are_refused_and_counted() -> None:
    port = free_udp_port()
    with Communication(TEAM, 2, gc_port=0, team_port=port) as comm:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as peer:
            peer.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            bad = {
                "team_malformed": [b"CBtm\xc1", b"\x00" * 40, pack_team_message(TeamMessage(TEAM, 3))[:-3]],
                "team_other_team": [pack_team_message(TeamMessage(TEAM + 1, 3, attack_cost=0.5))],
                "team_too_long": [pack_team_message(TeamMessage(TEAM, 3)) + b"\x00" * MAX_SIZE],
                "team_bad_number": [pack_team_message(TeamMessage(TEAM, 21))],
            }
            for datagrams in bad.values():
                for data in datagrams:
                    peer.sendto(data, (LOOPBACK_BROADCAST, port))
            good = TeamMessage(TEAM, 4, x=1.0, role="supporter", attack_cost=2.0, defend_cost=1.0, support_cost=0.5)
            peer.sendto(pack_team_message(good), (LOOPBACK_BROADCAST, port))
            wait_for(lambda: comm.counters.team_in == 1 and sum(comm.counters.rejected.values()) == 6, what="all")
        assert comm.counters.rejected == {reason: len(datagrams) for reason, datagrams in bad.items()}
        assert {n: m for n, (_, m) in comm.team_mates().items()} == {4: good}, "and it goes on hearing its mates"
