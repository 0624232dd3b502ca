"""Start and stop a player daemon as a child process (for the demo and the tests)."""

from __future__ import annotations

import ctypes
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Sequence

from station.app import LOOPBACK


def free_port(host: str = LOOPBACK, kind: socket.SocketKind = socket.SOCK_STREAM) -> int:
    """A TCP (or, with kind=SOCK_DGRAM, UDP) port free on `host` now (another process may take it first; rare)."""
    with socket.socket(socket.AF_INET, kind) as sock:
        sock.bind((host, 0))
        return sock.getsockname()[1]


def _die_with_parent() -> None:
    # Linux: the kernel sends the child SIGTERM if we die without stopping it (kill -9, crash).
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def stop_process(process: subprocess.Popen[str], timeout: float) -> int:
    """Stop a child daemon: SIGTERM, then SIGKILL after `timeout` s; its exit code. Safe to call twice."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    return process.returncode


#: The line the player prints once its dock listens (player/__main__.py).
LISTENING = re.compile(r"dock on (?P<host>\S+):(?P<port>\d+)\s*$")


class PlayerProcess:
    """`python -m player --sim --realtime --port P ...` as a child process in its own session.

    Its own session keeps a terminal's Ctrl-C for us: we stop the player
    ourselves, in order, instead of racing it. Its stdout is read for the line
    saying where the dock listens (so port 0 works) and passed on unless `quiet`.
    """

    def __init__(
        self,
        port: int,
        host: str = LOOPBACK,
        seed: int | None = None,
        token: str | None = None,
        extra: Sequence[str] = (),
        realtime: bool = True,
        quiet: bool = False,
    ) -> None:
        self.host, self.port = host, port
        self.argv = [sys.executable, "-m", "player", "--sim", "--port", str(port), "--host", host]
        if realtime:
            self.argv.append("--realtime")
        if seed is not None:
            self.argv += ["--seed", str(seed)]
        if token is not None:
            self.argv += ["--token", token]
        self.argv += list(extra)
        self._quiet = quiet
        self._listening = threading.Event()
        self.process: subprocess.Popen[str] | None = None

    def start(self) -> PlayerProcess:
        """Spawn the player (returns at once; see `wait_listening`)."""
        self.process = subprocess.Popen(
            self.argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL if self._quiet else None,
            text=True,
            start_new_session=True,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        threading.Thread(target=self._read_stdout, name=f"player-{self.port}-stdout", daemon=True).start()
        return self

    def wait_listening(self, timeout: float = 60.0) -> int:
        """Block until the player says its dock listens; its port. RuntimeError if it exits or takes too long."""
        if self.process is None:
            raise RuntimeError("player not started")
        deadline = time.monotonic() + timeout
        while not self._listening.wait(0.1):
            if self.process.poll() is not None:
                raise RuntimeError(f"player exited with code {self.process.returncode} before its dock listened")
            if time.monotonic() > deadline:
                raise RuntimeError(f"player's dock not listening after {timeout:g} s ({' '.join(self.argv)})")
        return self.port

    def _read_stdout(self) -> None:
        # Drained to the end: a child blocked on a full pipe would stall its loop.
        assert self.process is not None and self.process.stdout is not None
        for line in self.process.stdout:
            if not self._listening.is_set():
                found = LISTENING.search(line)
                if found:
                    self.port = int(found["port"])
                    self._listening.set()
            if not self._quiet:
                sys.stdout.write(line)
                sys.stdout.flush()

    @property
    def returncode(self) -> int | None:
        """The exit code once the player has exited, else None."""
        return None if self.process is None else self.process.poll()

    def kill(self) -> None:
        """SIGKILL: the player vanishes without a goodbye (for tests of reconnection)."""
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait()

    def pause(self) -> None:
        """SIGSTOP: the player hangs with its connections open (for tests of timeouts)."""
        if self.process is not None:
            os.kill(self.process.pid, signal.SIGSTOP)

    def resume(self) -> None:
        """SIGCONT after `pause()`."""
        if self.process is not None:
            os.kill(self.process.pid, signal.SIGCONT)

    def stop(self, timeout: float = 5.0) -> int | None:
        """SIGTERM, then SIGKILL after `timeout` s; returns the exit code. Safe to call twice."""
        return None if self.process is None else stop_process(self.process, timeout)

    def __enter__(self) -> PlayerProcess:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
