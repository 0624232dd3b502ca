"""What the station and player tests stand on: real servers and processes on 127.0.0.1, and a real browser.

A player process gets GameController ports of its own (`private_gc`), so that no stray GameController
packet on the machine changes its game. Browser tests drive the system Chromium with Playwright and are
skipped where either is missing (`needs_chromium`, and `browser_page` skips without Playwright).
`Collector` is a sink for a Core's outlets that keeps every message it publishes.
viser and the station are imported where they are used: they are slow to import, and a test of the
Core alone needs only `Collector`.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import pytest

from protocol.messages import CrashReport
from protocol.schema import Message
from station.player_process import PlayerProcess, free_port

if TYPE_CHECKING:
    import viser

    from station.app import StationApp

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--disable-sync",
    "--disable-quic",
]
needs_chromium = pytest.mark.skipif(
    not Path(CHROMIUM).exists(), reason=f"{CHROMIUM} is missing (apt-get install chromium)"
)
PAGE_WIDTH = 1400  # px, wide enough for the station's side panel and the 3D view


class Collector:
    """A sink for the Core's outlets (player.outlets.Outlets), keeping every message it is given, in order."""

    def __init__(self) -> None:
        self.messages: list[Message] = []

    def wants(self, stream: str) -> bool:
        return True

    def publish(self, msg: Message) -> None:
        self.messages.append(msg)

    def crashes(self) -> list[CrashReport]:
        """The crash reports among the messages."""
        return [m for m in self.messages if isinstance(m, CrashReport)]


@contextmanager
def viser_server() -> Iterator[viser.ViserServer]:
    """A viser server on a free port of 127.0.0.1, stopped afterwards."""
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield server
    finally:
        server.stop()


@contextmanager
def browser_page(url: str, height: int = 900) -> Iterator[Any]:
    """A Playwright page of the system Chromium (headless, PAGE_WIDTH x `height` px) opened at `url`."""
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": PAGE_WIDTH, "height": height})
            page.goto(url)
            yield page
        finally:
            browser.close()


def private_gc() -> list[str]:
    """Player options naming free GameController, return and team ports, which nothing else on the machine sends to."""
    gc_port, return_port, team_port = (free_port(kind=socket.SOCK_DGRAM) for _ in range(3))
    return ["--gc-port", str(gc_port), "--gc-return-port", str(return_port), "--team-port", str(team_port)]


@contextmanager
def station_on_player(seed: int) -> Iterator[StationApp]:
    """A real player process (camera on, private GameController ports) and a StationApp connected to it."""
    from station.app import StationApp

    player = PlayerProcess(0, seed=seed, extra=private_gc(), quiet=True).start()
    try:
        port = player.wait_listening(60.0)
        with StationApp("127.0.0.1", port, port=0) as app:
            yield app
    finally:
        player.stop()


class RefereedPlayer(NamedTuple):
    """A running player and what a test needs to referee it."""

    process: PlayerProcess
    port: int  # the dock's TCP port
    gc_port: int  # UDP: send GameController packets here
    returns: socket.socket  # UDP, bound to the player's GameController return port, 3 s timeout


@contextmanager
def refereed_player(*extra: str) -> Iterator[RefereedPlayer]:
    """A real-time player without camera (team 5, number 3) whose GameController the test plays."""
    gc_port, return_port = (free_port(kind=socket.SOCK_DGRAM) for _ in range(2))
    returns = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        returns.bind(("127.0.0.1", return_port))
        returns.settimeout(3.0)
        options = ["--no-camera", *extra, "--team", "5", "--number", "3", "--gc-port", str(gc_port),
                   "--gc-return-port", str(return_port)]
        process = PlayerProcess(port=0, extra=options, realtime=True, quiet=True).start()
        try:
            yield RefereedPlayer(process, process.wait_listening(60), gc_port, returns)
        finally:
            process.stop()
    finally:
        returns.close()
