"""A player stopped while it gets ready (numba compiling, minutes on a cold cache and busy cores) exits at once,
with no robot claimed (issue 15: the match's Ctrl-C waited for players deep in the compiler)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

from station.player_process import free_port


def test_a_player_sent_sigterm_while_it_warms_up_on_a_cold_cache_stops_there(tmp_path: Path) -> None:
    world = free_port()  # nothing listens there: the player must not get as far as claiming its robot
    argv = [sys.executable, "-m", "player", "--body", f"tcp://127.0.0.1:{world}", "--port", "0", "--planner", "chaser"]
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"), "PYTHONUNBUFFERED": "1"}  # a cold cache
    player = subprocess.Popen(
        argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env, start_new_session=True
    )
    try:
        assert player.stderr is not None
        seen = []
        for line in player.stderr:
            seen.append(line)
            if "warming up" in line:
                break
        player.send_signal(signal.SIGTERM)  # the kinematics' cold compile has only begun
        _, rest = player.communicate(timeout=120.0)
    finally:
        if player.poll() is None:
            player.kill()
            player.wait()
    said = "".join(seen) + rest
    assert "stopped while getting ready (SIGTERM)" in said, said[-2000:]
    assert player.returncode == 0
