"""Team numbers held for a match (station/match/team_ports.py): a match started beside another never picks its team
ports (two model matches started together once shared them: each GameController counted both red teams' messages and
took their goals away), the players still join a held port, and a held port is let go at the end. Real sockets on
the loopback broadcast address, real processes."""

from __future__ import annotations

import multiprocessing
import socket

import pytest

from protocol.gamecontroller import TEAM_PORT_BASE
from station.match.gc_link import LOOPBACK_BROADCAST
from station.match.runner import Match, MatchConfig
from station.match.team_ports import TeamPorts

FIRST = 180  # team numbers from here up: clear of the tests' fixed ones (61-66) and of a match's from 1


def test_a_second_match_beside_the_first_gets_other_team_numbers() -> None:
    with TeamPorts(first=FIRST) as first, TeamPorts(first=FIRST) as second:
        assert len(set(first.numbers) | set(second.numbers)) == 4, (first.numbers, second.numbers)
    with TeamPorts(first=FIRST) as again:  # let go at the end: the same numbers are free again
        assert again.numbers == first.numbers


def test_a_player_joins_a_held_port_and_hears_its_team() -> None:
    with TeamPorts(first=FIRST) as ports:
        port = TEAM_PORT_BASE + ports.numbers[0]
        with (
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as player,
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as mate,
        ):
            player.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as player/communication.py binds
            player.bind((LOOPBACK_BROADCAST, port))
            player.settimeout(5.0)
            mate.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            mate.sendto(b"hello", (LOOPBACK_BROADCAST, port))
            assert player.recv(64) == b"hello"


def _reserve(barrier: multiprocessing.synchronize.Barrier, out: multiprocessing.Queue, done: multiprocessing.Event):
    barrier.wait()  # all at once, as matches a bench starts together
    with TeamPorts(first=FIRST) as ports:
        out.put(ports.numbers)
        done.wait(30.0)


def test_matches_starting_together_in_other_processes_pick_disjoint_numbers() -> None:
    context = multiprocessing.get_context("spawn")
    barrier, out, done = context.Barrier(4), context.Queue(), context.Event()
    children = [context.Process(target=_reserve, args=(barrier, out, done)) for _ in range(4)]
    for child in children:
        child.start()
    try:
        picked = [out.get(timeout=60.0) for _ in children]
    finally:
        done.set()
        for child in children:
            child.join(30.0)
    numbers = [n for pair in picked for n in pair]
    assert len(set(numbers)) == len(numbers) == 8, picked


def test_too_few_free_ports_is_a_clear_error() -> None:
    with pytest.raises(RuntimeError, match=r"no 2 free team-message ports .* team 254 up"):
        TeamPorts(first=254)


def test_a_match_holds_its_team_numbers_until_it_is_closed() -> None:
    match = Match(MatchConfig(players=1))
    numbers = (match.settings.red_team, match.settings.blue_team)
    try:
        with TeamPorts(first=min(numbers)) as beside:
            assert not set(beside.numbers) & set(numbers), (beside.numbers, numbers)
    finally:
        match.close()
    with TeamPorts(first=min(numbers)) as after:
        assert after.numbers == numbers, "let go"
