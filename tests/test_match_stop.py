"""The match's stop path (issue 15: Ctrl-C must stop every process the match started, promptly): the players are
told at once and killed after one grace, and a Ctrl-C during a spawn leaves no child the match does not know."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import pytest

from station.match import runner
from station.match.deferred_interrupt import deferred_interrupt
from station.match.runner import Match
from station.player_process import LISTENING, DaemonProcess
from tests.test_match_world import short_match

# A daemon that notes each SIGTERM (the monotonic time, in the file named by argv[1]) and runs on, as a player
# deep in numba's compiler does.
STUBBORN = """
import signal, sys, time
def noted(*_):
    with open(sys.argv[1], "a") as notes:
        notes.write(f"{time.monotonic()}\\n")
signal.signal(signal.SIGTERM, noted)
print("dock on 127.0.0.1:1", flush=True)
while True:
    time.sleep(1.0)
"""
GRACE = 1.0  # s, PLAYER_STOP_GRACE for the test


def test_players_deaf_to_sigterm_are_all_told_at_once_then_killed_and_reaped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(runner, "PLAYER_STOP_GRACE", GRACE)
    match = Match(short_match(tmp_path))
    notes = tmp_path / "sigterm"
    players = match._players  # noqa: SLF001
    for number in (1, 2, 3):
        daemon = DaemonProcess([sys.executable, "-c", STUBBORN, str(notes)], 0, LISTENING, f"deaf-{number}", True)
        players[("red", number)] = daemon.start()
        daemon.wait_listening(60.0)
    match._stop_players()  # noqa: SLF001
    codes = [p.process.returncode for p in players.values() if p.process is not None]
    assert codes == [-signal.SIGKILL] * 3, f"each ran on after SIGTERM: killed after the grace, and reaped: {codes}"
    told = sorted(float(t) for t in notes.read_text().split())
    assert len(told) == 3, "each was sent SIGTERM once"
    assert told[-1] - told[0] < GRACE, f"told one after the other, a grace apart: {told}"


def test_a_ctrl_c_inside_deferred_interrupt_is_raised_on_leaving() -> None:
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)  # the handler runs here: it only notes the signal
            reached.append(True)
    assert reached, "the body ran to its end before the KeyboardInterrupt"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler, "the handler before is back"


def test_no_ctrl_c_inside_deferred_interrupt_raises_nothing() -> None:
    with deferred_interrupt():
        pass
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
