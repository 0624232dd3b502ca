"""Test helper: a full player Core (player.__main__.build_core) on a SimBody with a Dock, stepping in a thread."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from player.__main__ import build_core
from player.core import Core
from player.dock import Dock
from protocol.framing import Connection
from protocol.messages import PLAYER_STREAMS, Subscribe
from protocol.schema import Message
from sim.body import SimBody
from sim.config import SimConfig


class RunningCore:
    """`with RunningCore(...) as rc:` runs the Core until the block ends; `rc.station(...)` connects to it."""

    def __init__(
        self, seed: int = 1, camera: bool = True, setup: Callable[[Core, SimBody], None] | None = None
    ) -> None:
        self.body = SimBody(SimConfig(seed=seed, camera=camera))
        self.core = build_core(self.body)  # as the player daemon builds it: its commands, the truth monitor
        if setup is not None:
            setup(self.core, self.body)
        self.dock = Dock(name="p", team=1, number=2, streams=PLAYER_STREAMS, commands=self.core.commands.names, port=0)
        self.dock.start()
        self.core.dock = self.dock
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.core.run, args=(self.stop.is_set,), daemon=True)

    def __enter__(self) -> RunningCore:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop.set()
        self.thread.join(30)
        self.dock.stop()
        self.body.close()

    def station(self, streams: dict[str, float]) -> Connection:
        """A station connection, handshake done, subscribed to `streams` (name -> Hz)."""
        conn = Connection.connect("127.0.0.1", self.dock.port)
        conn.client_handshake("station", "pytest")
        conn.send(Subscribe(streams))
        return conn


def collect(conn: Connection, seconds: float) -> list[Message]:
    """Every message that arrives on `conn` within `seconds`."""
    out, end = [], time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            out.append(conn.receive(timeout=0.5).message)
        except TimeoutError:
            pass
    return out
