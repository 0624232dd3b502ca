"""The match's stop path (issue 15: Ctrl-C must stop every process the match started, promptly): the players are
told at once and killed after one grace, a Ctrl-C during a spawn leaves no child the match does not know, and a
second Ctrl-C during the stop does not cut it short (issue 15's review)."""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import FrameType

import pytest

from station.match import runner
from station.match.deferred_interrupt import deferred_interrupt
from station.match.runner import Match
from station.player_process import LISTENING, DaemonProcess
from tests.test_match_world import short_match

# A daemon that ignores SIGTERM (with argv[1] "deaf") and runs on, as a player deep in numba's compiler does; or,
# with "polite", one that SIGTERM ends. It says it listens once its handler is set.
STUB = """
import signal, sys, time
if sys.argv[1] == "deaf":
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
print("dock on 127.0.0.1:1", flush=True)
while True:
    time.sleep(1.0)
"""
GRACE = 1.0  # s, PLAYER_STOP_GRACE for the tests


@pytest.fixture
def stubs() -> Iterator[Callable[[str, str], DaemonProcess]]:
    """Starts stub daemons (`kind`, `name`), listening; every one is killed at the end, whatever the test did."""
    started: list[DaemonProcess] = []

    def start(kind: str, name: str) -> DaemonProcess:
        daemon = DaemonProcess([sys.executable, "-c", STUB, kind], 0, LISTENING, name, True)
        started.append(daemon.start())
        daemon.wait_listening(60.0)
        return daemon

    try:
        yield start
    finally:
        for daemon in started:
            daemon.kill()


def record_signals(daemon: DaemonProcess, calls: list[tuple[str, str]], before: Callable[[], None] = lambda: None):
    """Each terminate() and kill() of `daemon`'s process noted in `calls` as (name, what), `before` run first."""
    process = daemon.process
    assert process is not None
    for what in ("terminate", "kill"):
        sent = getattr(process, what)

        def noted(sent: Callable[[], None] = sent, what: str = what) -> None:
            before()
            calls.append((daemon.name, what))
            sent()

        setattr(process, what, noted)


def test_players_deaf_to_sigterm_are_all_told_at_once_then_killed_and_reaped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, stubs: Callable[[str, str], DaemonProcess]
) -> None:
    monkeypatch.setattr(runner, "PLAYER_STOP_GRACE", GRACE)
    match = Match(short_match(tmp_path))
    calls: list[tuple[str, str]] = []
    players = match._players  # noqa: SLF001
    for number, kind in ((1, "deaf"), (2, "polite"), (3, "deaf")):
        players[("red", number)] = stubs(kind, f"red-{number}")
        record_signals(players[("red", number)], calls)
    match._stop_players()  # noqa: SLF001
    codes = [p.process.returncode for p in players.values() if p.process is not None]
    assert codes == [-signal.SIGKILL, -signal.SIGTERM, -signal.SIGKILL], f"each deaf one killed, and reaped: {codes}"
    told = [("red-1", "terminate"), ("red-2", "terminate"), ("red-3", "terminate")]
    assert calls == [*told, ("red-1", "kill"), ("red-3", "kill")], "all told before any is killed, once each"


def test_a_second_ctrl_c_during_the_stop_still_stops_every_process(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, stubs: Callable[[str, str], DaemonProcess]
) -> None:
    """Ctrl-C once while playing, and once more while the match stops its players (deaf to SIGTERM): every
    process is stopped all the same (the world, stopped after the players, too), the summary is written, and
    the match ends on a KeyboardInterrupt (before the fix the second one cut the stops short)."""
    monkeypatch.setattr(runner, "PLAYER_STOP_GRACE", GRACE)
    match = Match(short_match(tmp_path))
    calls: list[tuple[str, str]] = []
    seconds: list[bool] = []

    def ctrl_c_again() -> None:
        if not seconds:
            seconds.append(True)
            os.kill(os.getpid(), signal.SIGINT)

    def start(stack: list[Callable[[], None]], _progress: object) -> None:
        world = stubs("polite", "world")
        stack.append(world.stop)
        stack.append(match._stop_players)  # noqa: SLF001
        for number in (1, 2):
            match._players[("red", number)] = stubs("deaf", f"red-{number}")  # noqa: SLF001
            record_signals(match._players[("red", number)], calls, before=ctrl_c_again)  # noqa: SLF001
        started.extend([world, *match._players.values()])  # noqa: SLF001

    def play(_progress: object) -> None:
        os.kill(os.getpid(), signal.SIGINT)  # the first Ctrl-C
        time.sleep(10.0)

    started: list[DaemonProcess] = []
    monkeypatch.setattr(match, "_start", start)
    monkeypatch.setattr(match, "_play", play)
    with pytest.raises(KeyboardInterrupt):
        match.run(progress=lambda _line: None)
    assert seconds, "the second Ctrl-C came during the players' stop"
    running = [d.name for d in started if d.returncode is None]
    assert len(started) == 3 and not running, f"still running after the stop: {running}"
    assert calls[-2:] == [("red-1", "kill"), ("red-2", "kill")], calls
    assert json.loads((tmp_path / "summary.json").read_text())["wall_time"] > 0, "the summary is written"


@pytest.fixture
def sigint_restored() -> Iterator[None]:
    """The SIGINT handler before the test is set again after it."""
    before = signal.getsignal(signal.SIGINT)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)


def ctrl_c() -> None:
    """A SIGINT to ourselves; the handler runs on the main thread before this returns (in the sleep)."""
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(0.2)


def test_a_ctrl_c_inside_deferred_interrupt_is_raised_on_leaving(sigint_restored: None) -> None:
    signal.signal(signal.SIGINT, signal.default_int_handler)
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt():
            ctrl_c()  # the handler only notes the signal
            reached.append(True)
    assert reached, "the body ran to its end before the KeyboardInterrupt"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler, "the handler before is back"


def test_no_ctrl_c_inside_deferred_interrupt_raises_nothing(sigint_restored: None) -> None:
    signal.signal(signal.SIGINT, signal.default_int_handler)
    with deferred_interrupt():
        pass
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_ctrl_c_inside_deferred_interrupt_goes_to_the_handler_before_ignored_or_ours(sigint_restored: None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with deferred_interrupt():
        ctrl_c()
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN, "ignored before: ignored on leaving, nothing raised"
    seen: list[int] = []

    def ours(signum: int, _frame: FrameType | None) -> None:
        seen.append(signum)

    signal.signal(signal.SIGINT, ours)
    with deferred_interrupt():
        ctrl_c()
        assert not seen, "held back inside"
    assert seen == [signal.SIGINT], "our handler called once on leaving, and no KeyboardInterrupt"


def test_a_ctrl_c_inside_deferred_interrupt_is_kept_when_the_body_raised(sigint_restored: None) -> None:
    signal.signal(signal.SIGINT, signal.default_int_handler)
    with pytest.raises(KeyboardInterrupt) as raised:
        with deferred_interrupt():
            ctrl_c()
            raise RuntimeError("the body failed")
    assert isinstance(raised.value.__context__, RuntimeError), "the body's error chained, not lost"
    with pytest.raises(RuntimeError):  # no Ctrl-C: the body's error goes on
        with deferred_interrupt():
            raise RuntimeError("the body failed")
