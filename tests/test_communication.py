"""player.communication.Communication over real UDP sockets on loopback.

A stand-in GameController (a plain socket sending pack_control bytes) drives the game state; return packets
are caught on a socket bound at gc_return_port and checked with unpack_return; team mates are further
Communication objects on the same team port.
"""

from __future__ import annotations

import dataclasses
import math
import random
import socket
import threading
import time
from collections.abc import Callable, Iterator, Sequence

import pytest

from player.communication import LOG_EVERY, LOOPBACK_BROADCAST, Communication
from protocol.errors import ProtocolError
from protocol.gamecontroller import (
    CONTROL_SIZE,
    MAX_PLAYERS,
    ControlPacket,
    RobotInfo,
    TeamInfo,
    pack_control,
    unpack_return,
)
from protocol.teammessage import TeamMessage, pack_team_message
from tests.waiting import wait_for

TEAM, NUMBER, OTHER = 5, 2, 9
PUSHING, UNKNOWN_PENALTY = 2, 12
INTERVAL = 0.05  # s between return packets in these tests


# --- helpers ----------------------------------------------------------------------------


def free_udp_port() -> int:
    """A UDP port nobody uses right now (for the team port, which several objects must share)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def udp_socket(bind: tuple[str, int] | None = None, timeout: float = 1.0) -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
    if bind:
        s.bind(bind)
    s.settimeout(timeout)
    return s


def team(number: int, *, score: int = 0, penalties: dict[int, tuple[int, int]] | None = None) -> TeamInfo:
    """TeamInfo with `penalties` {player number: (penalty, secs till unpenalised)}."""
    penalties = penalties or {}
    players = tuple(RobotInfo(*penalties.get(k + 1, (0, 0))) for k in range(MAX_PLAYERS))
    return TeamInfo(team_number=number, score=score, message_budget=1200, players=players)


def control(state: int = 3, teams: tuple[TeamInfo, TeamInfo] | None = None, **fields: int) -> bytes:
    return pack_control(ControlPacket(state=state, teams=teams or (team(TEAM), team(OTHER)), **fields))


class Log:
    """A log sink that keeps what it is given."""

    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []
        self._lock = threading.Lock()

    def __call__(self, level: str, text: str) -> None:
        with self._lock:
            self.lines.append((level, text))

    def matching(self, word: str) -> list[tuple[str, str]]:
        with self._lock:
            return [line for line in self.lines if word in line[1]]


@dataclasses.dataclass
class Rig:
    """A started Communication with a stand-in GameController and a return packet catcher."""

    comm: Communication
    gc: socket.socket  # sends control packets
    returns: socket.socket  # bound at the gc_return_port
    log: Log

    def send(self, data: bytes) -> None:
        self.gc.sendto(data, ("127.0.0.1", self.comm.gc_port))

    def handled(self) -> tuple[int, int]:
        """(control, team) datagrams the Communication has dealt with, accepted or refused."""
        c = self.comm.counters
        refused = {
            kind: sum(n for reason, n in c.rejected.items() if reason.startswith(kind)) for kind in ("gc", "team")
        }
        return c.accepted + refused["gc"], c.team_in + refused["team"]

    def send_batched(self, datagrams: Sequence[bytes], team_datagrams: Sequence[bytes] = (), batch: int = 50) -> None:
        """Send control (and team) datagrams, `batch` at a time, each batch handled before the next is sent:
        loopback UDP drops what a full receive buffer cannot hold."""
        with udp_socket() as team_sender:
            for start in range(0, max(len(datagrams), len(team_datagrams)), batch):
                control_batch, team_batch = datagrams[start : start + batch], team_datagrams[start : start + batch]
                gc_before, team_before = self.handled()
                for data in control_batch:
                    self.send(data)
                for data in team_batch:
                    team_sender.sendto(data, (LOOPBACK_BROADCAST, self.comm.team_port))
                expected = (gc_before + len(control_batch), team_before + len(team_batch))
                wait_for(lambda expected=expected: self.handled() == expected, what="a batch to be handled")

    def send_and_wait(self, data: bytes) -> None:
        self.send_batched([data])

    def drain_returns(self) -> None:
        self.returns.settimeout(0.0)
        try:
            while True:
                self.returns.recv(100)
        except OSError:
            pass
        self.returns.settimeout(1.0)


@pytest.fixture
def make_rig() -> Iterator[Callable[..., Rig]]:
    made: list[Rig] = []

    def make(**options: object) -> Rig:
        returns = udp_socket(("127.0.0.1", 0))
        log = Log()
        settings = {"gc_port": 0, "gc_return_port": returns.getsockname()[1], "team_port": free_udp_port(),
                    "return_interval": INTERVAL, "log": log, **options}
        comm = Communication(TEAM, NUMBER, **settings)  # type: ignore[arg-type]
        rig = Rig(comm, udp_socket(), returns, log)
        made.append(rig)
        comm.start()
        return rig

    yield make
    for rig in made:
        rig.comm.stop()
        rig.gc.close()
        rig.returns.close()


@pytest.fixture
def rig(make_rig: Callable[..., Rig]) -> Rig:
    return make_rig()


# --- construction and defaults -------------------------------------------------------------


def test_defaults_before_any_packet(make_rig: Callable[..., Rig]) -> None:
    game = make_rig().comm.game_state()
    assert (game.state, game.penalty, game.team, game.packets_received, game.last_packet_age) == (
        "INITIAL", "NONE", TEAM, 0, None,
    )
    assert make_rig(default_state="PLAYING").comm.game_state().state == "PLAYING"


@pytest.mark.parametrize(
    "args, options",
    [((TEAM, 0), {}), ((TEAM, 21), {}), ((255, 1), {}), ((-1, 1), {}), ((TEAM, 1), {"default_state": "PLAY"}),
     ((TEAM, 1), {"return_interval": 0.0})],
)
def test_bad_construction(args: tuple[int, int], options: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        Communication(*args, **options)  # type: ignore[arg-type]


def test_default_ports_and_addresses() -> None:
    comm = Communication(17, 3)
    assert (comm.gc_host, comm.gc_port, comm.gc_return_port) == ("127.0.0.1", 3838, 3939)
    assert (comm.team_host, comm.team_bind, comm.team_port) == (LOOPBACK_BROADCAST, LOOPBACK_BROADCAST, 10017)
    assert comm.gc_address is None and comm.message_budget is None


# --- control packets in ------------------------------------------------------------------


def test_control_packets_drive_the_game_state(rig: Rig) -> None:
    rig.send_and_wait(control(1, secondary_time=45, kicking_team=TEAM, secs_remaining=600, first_half=1))
    game = rig.comm.game_state()
    assert (game.state, game.secondary_time, game.kicking_team, game.first_half) == ("READY", 45, TEAM, True)
    assert game.packets_received == 1 and game.last_packet_age is not None and 0 <= game.last_packet_age < 1
    assert rig.comm.message_budget == 1200

    # Our team second in the packet, penalised; a team mate's penalty is not ours.
    penalised = (team(OTHER, score=1), team(TEAM, score=2, penalties={NUMBER: (PUSHING, 30), 3: (4, 10)}))
    rig.send_and_wait(control(3, penalised, set_play=4, first_half=0, kicking_team=OTHER, secs_remaining=-3))
    game = rig.comm.game_state()
    assert (game.state, game.set_play, game.first_half, game.kicking_team, game.secs_remaining) == (
        "PLAYING", "KICK_IN", False, OTHER, -3,
    )
    assert (game.our_score, game.their_score) == (2, 1)
    assert (game.penalty, game.secs_till_unpenalised) == ("PUSHING", 30)

    rig.send_and_wait(control(3, (team(OTHER, score=1), team(TEAM, score=2))))
    game = rig.comm.game_state()
    assert (game.state, game.penalty, game.secs_till_unpenalised, game.packets_received) == ("PLAYING", "NONE", 0, 3)
    assert rig.log.matching("game state PLAYING, penalty PUSHING")


def test_gc_address_is_the_sender(rig: Rig) -> None:
    rig.send_and_wait(control())
    assert rig.comm.gc_address == ("127.0.0.1", rig.gc.getsockname()[1])


def test_unknown_penalty_code_still_counts_as_penalised(rig: Rig) -> None:
    rig.send_and_wait(control(3, (team(TEAM, penalties={NUMBER: (UNKNOWN_PENALTY, 5)}), team(OTHER))))
    assert rig.comm.game_state().penalty == f"UNKNOWN({UNKNOWN_PENALTY})"


@pytest.mark.parametrize(
    "data, reason",
    [
        (control(teams=(team(7), team(8))), "gc_other_team"),
        (b"RGmf" + control()[4:], "gc_header"),
        (control()[:4] + b"\x11" + control()[5:], "gc_version"),
        (control()[:-1], "gc_length"),
        (control() + b"\x00", "gc_length"),  # a valid 118-byte prefix must not pass as a packet
        (b"", "gc_header"),
        (control(state=6), "gc_bad_value"),
        (control(set_play=6), "gc_bad_value"),
    ],
)
def test_refused_control_packets_change_nothing(rig: Rig, data: bytes, reason: str) -> None:
    rig.send_and_wait(data)
    game = rig.comm.game_state()
    assert game.state == "INITIAL" and game.packets_received == 0 and game.packets_rejected == 1
    assert rig.comm.counters.rejected == {reason: 1}
    assert rig.comm.gc_address is None
    assert rig.log.matching(reason)


def test_log_is_rate_limited(rig: Rig) -> None:
    bad = b"XXXX" + control()[4:]
    rig.send_batched([bad] * (2 * LOG_EVERY + 50))
    assert rig.comm.counters.rejected == {"gc_header": 2 * LOG_EVERY + 50}
    assert [text.split("[")[-1] for _, text in rig.log.matching("gc_header")] == [
        "gc_header x1]", f"gc_header x{LOG_EVERY + 1}]", f"gc_header x{2 * LOG_EVERY + 1}]",
    ]


def corrupt(rng: random.Random, valid: bytes) -> bytes:
    """One datagram of a random kind: junk, or a valid packet with something broken (or, by chance, not)."""
    kind = rng.randrange(6)
    if kind == 0:
        return rng.randbytes(rng.randrange(0, 300))
    if kind == 1:
        return rng.randbytes(4) + valid[4:]  # header
    if kind == 2:
        return valid[:4] + bytes([rng.choice([0, 4, 6, 17, 19, 255])]) + valid[5:]  # version
    if kind == 3:
        return valid[: rng.randrange(CONTROL_SIZE)]  # truncated
    if kind == 4:
        return valid + rng.randbytes(rng.randrange(1, 64))  # extended
    flipped = bytearray(valid)  # random bytes anywhere: may still be a valid packet
    for _ in range(rng.randrange(1, 6)):
        flipped[rng.randrange(len(flipped))] = rng.randrange(256)
    return bytes(flipped)


def test_a_thousand_bad_datagrams_do_not_stop_it(rig: Rig) -> None:
    rng = random.Random(20061)
    valid = control(2)
    datagrams = [corrupt(rng, valid) for _ in range(1000)]
    rig.send_batched(datagrams, [data[:140] for data in datagrams])  # the same junk at the team port
    counters = rig.comm.counters
    assert counters.accepted + sum(n for r, n in counters.rejected.items() if r.startswith("gc_")) == 1000
    assert sum(n for r, n in counters.rejected.items() if r.startswith("team_")) == 1000
    assert "internal" not in counters.rejected
    assert counters.rejected["gc_header"] > 100 and counters.rejected["gc_length"] > 100

    rig.send_and_wait(control(4, secs_remaining=1234))
    game = rig.comm.game_state()
    assert (game.state, game.secs_remaining, game.penalty) == ("FINISHED", 1234, "NONE")
    assert len(rig.log.lines) < 100  # rate-limited: a flood of junk is not a flood of log lines


# --- return packets out -------------------------------------------------------------------------


def test_return_packets_answer_control_packets(rig: Rig) -> None:
    rig.comm.set_report(fallen=True, x=1.25, y=-0.5, theta=0.75, ball_age=3.0, ball_x=0.2, ball_y=-0.1)
    rig.returns.settimeout(0.2)
    with pytest.raises(TimeoutError):  # nothing before a GameController is heard
        rig.returns.recv(100)
    rig.returns.settimeout(1.0)
    rig.send(control())
    data, _ = rig.returns.recvfrom(100)
    packet = unpack_return(data)
    assert (packet.player_number, packet.team_number, packet.fallen) == (NUMBER, TEAM, True)
    assert packet.x == pytest.approx(1.25) and packet.y == pytest.approx(-0.5) and packet.theta == pytest.approx(0.75)
    assert (packet.ball_age, packet.ball_x, packet.ball_y) == pytest.approx((3.0, 0.2, -0.1))

    # Paced by return_interval: at most one a period (Event.wait never returns early), not a flood.
    window, count = 0.25, 0
    end = time.monotonic() + window
    while (left := end - time.monotonic()) > 0:
        rig.returns.settimeout(left)
        try:
            unpack_return(rig.returns.recv(100))
            count += 1
        except TimeoutError:
            break
    assert 1 <= count <= window / INTERVAL + 2
    wait_for(lambda: rig.comm.counters.returns_sent >= count + 1, what="the return packet counter")


def test_return_packets_stop_when_the_gamecontroller_goes_quiet(make_rig: Callable[..., Rig]) -> None:
    rig = make_rig(gc_timeout=0.3)
    rig.send(control())
    rig.returns.recv(100)
    time.sleep(0.45)
    rig.drain_returns()
    rig.returns.settimeout(0.3)
    with pytest.raises(TimeoutError):
        rig.returns.recv(100)
    assert rig.log.matching("return packets stop")
    rig.returns.settimeout(1.0)
    rig.send(control())  # and start again when it speaks again
    unpack_return(rig.returns.recv(100))


def test_the_gamecontroller_timeout_counts_simulated_time(make_rig: Callable[..., Rig]) -> None:
    """In a run 20x faster than real time, 2 simulated seconds of silence (0.1 s of wall time) stop the returns."""
    speedup, start = 20.0, time.monotonic()
    rig = make_rig(gc_timeout=2.0, clock=lambda: speedup * (time.monotonic() - start))
    rig.send(control())
    unpack_return(rig.returns.recv(100))
    time.sleep(0.1 + 2 * INTERVAL)  # 2 simulated seconds, and a return interval to notice
    assert rig.comm.game_state().last_packet_age > 2.0  # s, simulated
    rig.drain_returns()
    rig.returns.settimeout(0.5)  # 10 simulated seconds: the wall clock's count would still be within 2 s
    with pytest.raises(TimeoutError):
        rig.returns.recv(100)
    assert rig.log.matching("return packets stop")


def test_non_finite_report_is_never_sent(rig: Rig) -> None:
    rig.comm.set_report(fallen=False, x=math.nan, y=0.0, theta=0.0, ball_age=-1.0, ball_x=0.0, ball_y=0.0)
    rig.send(control())
    wait_for(lambda: rig.comm.counters.send_errors.get("return_invalid", 0) >= 2, what="refused return packets")
    rig.returns.settimeout(0.0)
    with pytest.raises(OSError):
        rig.returns.recv(100)
    assert rig.log.matching("return_invalid")
    rig.comm.set_report(fallen=False, x=0.5, y=0.0, theta=0.0, ball_age=-1.0, ball_x=0.0, ball_y=0.0)
    rig.returns.settimeout(1.0)
    assert unpack_return(rig.returns.recv(100)).x == pytest.approx(0.5)


# --- team messages ---------------------------------------------------------------------------------


@pytest.fixture
def squad() -> Iterator[list[Communication]]:
    """Three players of one team on one machine, sharing a team port."""
    port = free_udp_port()
    players = [Communication(TEAM, n, gc_port=0, team_port=port, log=Log()) for n in (1, 2, 3)]
    for p in players:
        p.start()
    yield players
    for p in players:
        p.stop()


def test_team_mates_hear_each_other_but_not_themselves(squad: list[Communication]) -> None:
    for p in squad:
        p.send_team_message(TeamMessage(TEAM, p.number, x=float(p.number), role=f"role{p.number}"))
    for p in squad:
        others = {q.number for q in squad} - {p.number}
        wait_for(lambda p=p, others=others: set(p.team_mates()) == others, what=f"player {p.number}'s mates")
        for number, (received, msg) in p.team_mates().items():
            assert (msg.number, msg.x, msg.role) == (number, float(number), f"role{number}")
            assert 0 <= time.monotonic() - received < 3
    for p in squad:  # own echoes: dropped and counted, not logged as a warning
        wait_for(lambda p=p: p.counters.rejected.get("team_own_echo") == 1, what=f"player {p.number}'s echo")
        c = p.counters
        assert (c.team_in, c.team_out, c.rejected) == (2, 1, {"team_own_echo": 1})
        log = p._log_fn  # the fixture's Log
        assert isinstance(log, Log) and [level for level, _ in log.matching("came back")] == ["DEBUG"]


def test_latest_message_per_player_wins(squad: list[Communication]) -> None:
    sender, receiver = squad[0], squad[1]
    for k in range(5):
        sender.send_team_message(TeamMessage(TEAM, sender.number, x=float(k)))
    wait_for(lambda: receiver.counters.team_in == 5, what="five messages")
    assert receiver.team_mates()[sender.number][1].x == 4.0


@pytest.mark.parametrize(
    "data, reason",
    [
        (pack_team_message(TeamMessage(OTHER, 4)), "team_other_team"),
        (pack_team_message(TeamMessage(TEAM, 0)), "team_bad_number"),
        (pack_team_message(TeamMessage(TEAM, 21)), "team_bad_number"),
        (pack_team_message(TeamMessage(TEAM, NUMBER)), "team_same_number"),  # not our echo: another sender
        (b"CBtm\xc1", "team_malformed"),
        (control(), "team_malformed"),
        (b"CBtm" + b"\x00" * 200, "team_too_long"),
    ],
)
def test_bad_team_datagrams_are_counted(rig: Rig, data: bytes, reason: str) -> None:
    with udp_socket() as s:
        s.sendto(data, (LOOPBACK_BROADCAST, rig.comm.team_port))
        wait_for(lambda: rig.comm.counters.rejected.get(reason) == 1, what=reason)
        s.sendto(pack_team_message(TeamMessage(TEAM, 4)), (LOOPBACK_BROADCAST, rig.comm.team_port))
        wait_for(lambda: 4 in rig.comm.team_mates(), what="a good message after the bad one")
    assert set(rig.comm.team_mates()) == {4}


def test_send_team_message_checks(make_rig: Callable[..., Rig]) -> None:
    comm = make_rig().comm
    with pytest.raises(ValueError):
        comm.send_team_message(TeamMessage(TEAM, NUMBER + 1))
    with pytest.raises(ValueError):
        comm.send_team_message(TeamMessage(OTHER, NUMBER))
    with pytest.raises(ProtocolError, match="exceeds 128"):
        comm.send_team_message(TeamMessage(TEAM, NUMBER, role="x" * 100))
    assert comm.counters.team_out == 0
    with pytest.raises(RuntimeError):
        Communication(TEAM, NUMBER).send_team_message(TeamMessage(TEAM, NUMBER))


# --- several players and one GameController broadcasting on loopback -----------------------------


def test_broadcast_gamecontroller_reaches_every_player() -> None:
    port = free_udp_port()
    players = [Communication(TEAM, n, gc_host=LOOPBACK_BROADCAST, gc_port=port, team_port=free_udp_port(),
                             log=Log()) for n in (1, 2)]
    with players[0], players[1], udp_socket() as gc:
        gc.sendto(control(1), (LOOPBACK_BROADCAST, port))
        for p in players:
            wait_for(lambda p=p: p.game_state().state == "READY", what=f"player {p.number} READY")


# --- life cycle -----------------------------------------------------------------------------------


def threads_of(comm: Communication) -> list[threading.Thread]:
    suffix = f"-{comm.team}-{comm.number}"
    return [t for t in threading.enumerate() if t.name.startswith("comm-") and t.name.endswith(suffix)]


def test_stop_is_idempotent_and_ends_the_threads() -> None:
    comm = Communication(7, 1, gc_port=0, team_port=free_udp_port(), log=Log())
    comm.stop()  # before start: nothing to do, and the object is spent
    with pytest.raises(RuntimeError):
        comm.start()
    comm = Communication(7, 1, gc_port=0, team_port=free_udp_port(), log=Log())
    comm.start()
    assert len(threads_of(comm)) == 2
    with pytest.raises(RuntimeError):
        comm.start()
    start = time.monotonic()
    comm.stop()
    comm.stop()
    assert time.monotonic() - start < 1.0 and threads_of(comm) == []
    assert comm.game_state().state == "INITIAL"  # still readable after stop


def test_a_broken_log_sink_does_not_matter(make_rig: Callable[..., Rig]) -> None:
    def broken(level: str, text: str) -> None:
        raise RuntimeError("log sink down")

    rig = make_rig(log=broken)
    rig.send_and_wait(b"junk")
    rig.send_and_wait(control(1))
    assert rig.comm.game_state().state == "READY"
