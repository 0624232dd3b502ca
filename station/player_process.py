"""Start and stop our daemons as child processes: a player, the world (for the demo, matches and the tests)."""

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
from typing import Self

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
#: The line the world prints once it listens (sim/__main__.py).
WORLD_LISTENING = re.compile(r"world on (?P<host>\S+):(?P<port>\d+)\s*$")


class DaemonProcess:
    """One of our daemons as a child process in its own session; `wait_listening` learns its port.

    Its own session keeps a terminal's Ctrl-C for us: we stop the child ourselves, in order, instead
    of racing it. Its stdout is read for the line saying where it listens (`listening`, with groups host
    and port, so port 0 works) and passed on unless `quiet`.
    """

    def __init__(
        self, argv: Sequence[str], port: int, listening: re.Pattern[str], name: str, quiet: bool = False
    ) -> None:
        self.argv = list(argv)
        self.port = port
        self.name = name
        self._pattern = listening
        self._quiet = quiet
        self._listening = threading.Event()
        self.process: subprocess.Popen[str] | None = None

    def start(self) -> Self:
        """Spawn the child (returns at once; see `wait_listening`)."""
        self.process = subprocess.Popen(
            self.argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL if self._quiet else None,
            text=True,
            start_new_session=True,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        threading.Thread(target=self._read_stdout, name=f"{self.name}-stdout", daemon=True).start()
        return self

    def restart(self) -> Self:
        """Start the same command again after the child exited (a crashed player rebooted in a match)."""
        if self.process is not None and self.process.poll() is None:
            raise RuntimeError(f"{self.name} is still running")
        self._listening.clear()
        return self.start()

    def wait_listening(self, timeout: float = 60.0) -> int:
        """Block until the child says it listens; its port. RuntimeError if it exits or takes too long."""
        if self.process is None:
            raise RuntimeError(f"{self.name} not started")
        deadline = time.monotonic() + timeout
        while not self._listening.wait(0.1):
            if self.process.poll() is not None:
                raise RuntimeError(f"{self.name} exited with code {self.process.returncode} before it listened")
            if time.monotonic() > deadline:
                raise RuntimeError(f"{self.name} not listening after {timeout:g} s ({' '.join(self.argv)})")
        return self.port

    def _read_stdout(self) -> None:
        # Drained to the end: a child blocked on a full pipe would stall its loop.
        assert self.process is not None and self.process.stdout is not None
        for line in self.process.stdout:
            if not self._listening.is_set():
                found = self._pattern.search(line)
                if found:
                    self.port = int(found["port"])
                    self._listening.set()
            if not self._quiet:
                sys.stdout.write(line)
                sys.stdout.flush()

    @property
    def returncode(self) -> int | None:
        """The exit code once the child has exited, else None."""
        return None if self.process is None else self.process.poll()

    def kill(self) -> None:
        """SIGKILL: the child vanishes without a goodbye (for tests of reconnection, a crash in a match)."""
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait()

    def pause(self) -> None:
        """SIGSTOP: the child hangs with its connections open (for tests of timeouts)."""
        if self.process is not None:
            os.kill(self.process.pid, signal.SIGSTOP)

    def resume(self) -> None:
        """SIGCONT after `pause()`."""
        if self.process is not None:
            os.kill(self.process.pid, signal.SIGCONT)

    def stop(self, timeout: float = 5.0) -> int | None:
        """SIGTERM, then SIGKILL after `timeout` s; returns the exit code. Safe to call twice."""
        return None if self.process is None else stop_process(self.process, timeout)

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


class PlayerProcess(DaemonProcess):
    """`python -m player --sim --realtime --port P ...`: a player with a world of its own (the demo, tests)."""

    def __init__(
        self,
        port: int,
        host: str = LOOPBACK,
        seed: int | None = None,
        token: str | None = None,
        extra: Sequence[str] = (),
        realtime: bool = True,
        quiet: bool = False,
        body: Sequence[str] = ("--sim",),
        name: str | None = None,
    ) -> None:
        """`body`: how the player gets its body: `--sim` (its own world) or `--body tcp://HOST:PORT --team T
        --number N` (a robot of a shared world)."""
        self.host = host
        argv = [sys.executable, "-m", "player", *body, "--port", str(port), "--host", host]
        if realtime:
            argv.append("--realtime")
        if seed is not None:
            argv += ["--seed", str(seed)]
        if token is not None:
            argv += ["--token", token]
        argv += list(extra)
        super().__init__(argv, port, LISTENING, name or f"player-{port}", quiet)


class WorldProcess(DaemonProcess):
    """`python -m sim --port P ...`: the shared world, cerberus-sim (its options in `extra`)."""

    def __init__(self, port: int = 0, host: str = LOOPBACK, extra: Sequence[str] = (), quiet: bool = False) -> None:
        self.host = host
        argv = [sys.executable, "-m", "sim", "--port", str(port), "--host", host, *extra]
        super().__init__(argv, port, WORLD_LISTENING, "world", quiet)
