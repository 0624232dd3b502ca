"""What a hostile peer sends, for the tests of every end of a link (dock, console, station)."""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable

MB = 1 << 20


def send_junk(send: Callable[[bytes], object], megabytes: int) -> int:
    """Send up to `megabytes` MB of zero bytes with `send`, one MB at a time; how many MB went out before
    the other end closed (an OSError ends it: that is what a test wants to see)."""
    junk = b"\x00" * MB
    for sent in range(megabytes):
        try:
            send(junk)
        except OSError:
            return sent
    return megabytes


def trickle(sock: socket.socket, stop: threading.Event, period: float = 0.1) -> threading.Thread:
    """A started thread sending `sock` one byte every `period` s until `stop` is set or the other end closes:
    a peer that is never quite silent, so a timeout per read never fires."""

    def run() -> None:
        while not stop.wait(period):
            try:
                sock.sendall(b"x")
            except OSError:
                return

    thread = threading.Thread(target=run, name="trickle", daemon=True)
    thread.start()
    return thread
